// A mask that keeps features off the water (beyond the paper). Water carries no information about
// the boat's motion: its texture, glints and reflections move with the waves. With the camera's
// attitude known from the gyro (R_world_cam), every pixel whose ray points more than
// `below_horizon_deg` below the horizon is water or the very foot of a bank; they are masked out.
// The horizon moves with roll and pitch, so the mask is recomputed every frame.
#pragma once

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "tamar/estimator/camera_model.hpp"

namespace tamar {

/// CV_8UC1 of the camera's size: 255 where the ray's elevation is above -below_horizon_deg,
/// 0 below. Computed on a grid of `cell_px` cells (rays through cell centres) and expanded.
cv::Mat belowHorizonMask(const PinholeRadtan& camera, const Eigen::Matrix3d& R_world_cam, double below_horizon_deg,
                         int cell_px = 8);

}  // namespace tamar
