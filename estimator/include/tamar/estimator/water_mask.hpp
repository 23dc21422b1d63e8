// A mask that keeps features off the water (beyond the paper). Water carries no information about
// the boat's motion: its texture, glints and reflections move with the waves. With the camera's
// attitude known from the gyro (R_world_cam), every pixel whose ray points more than
// `below_horizon_deg` below the horizon is water or the very foot of a bank; they are masked out.
// The horizon moves with roll and pitch, so the mask is recomputed every frame.
#pragma once

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "tamar/estimator/camera_model.hpp"

namespace tamar {

/// The mask of one camera: the rays through its cells' centres are unprojected once (the lens
/// model's iterative undistortion, ~0.4 ms a frame when it was redone every frame), so that a
/// frame costs one rotation per cell. The same mask, bit for bit, as unprojecting every frame.
class WaterMask {
 public:
  /// `cell_px`: the mask is decided per cell of this size (values < 1 are taken as 1).
  WaterMask(const PinholeRadtan& camera, double below_horizon_deg, int cell_px = 8);
  /// CV_8UC1 of the camera's size: 255 where the ray's elevation is above -below_horizon_deg,
  /// 0 below.
  cv::Mat mask(const Eigen::Matrix3d& R_world_cam) const;

 private:
  int width_px_, height_px_, cell_px_, gw_, gh_;
  double min_sin_;
  std::vector<Eigen::Vector3d> m_cell_;  ///< unprojected cell centres, row-major
};

/// One mask, for callers that make one (WaterMask keeps the rays for a camera's every frame).
cv::Mat belowHorizonMask(const PinholeRadtan& camera, const Eigen::Matrix3d& R_world_cam, double below_horizon_deg,
                         int cell_px = 8);

}  // namespace tamar
