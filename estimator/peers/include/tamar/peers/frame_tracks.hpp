// The image front of the map estimators (the peers and tamar): a frame of the camera's size, made
// grey, tracked by our FeatureTracker with the gyro's rotation since the last frame as the
// prediction and our water mask (VoOptions::water_mask_below_horizon_deg): the same tracks as ours.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/estimator/feature_tracker.hpp"
#include "tamar/estimator/messages.hpp"

namespace tamar::peers {

class FrameTracks {
 public:
  FrameTracks(const PinholeRadtan& camera, const TrackerOptions& tracker, double water_mask_below_horizon_deg);

  /// The tracks of `frame`, or nullptr when the frame is invalid or not the camera's size (the
  /// caller reports it lost). `R_world_cam_gyro`: the front end's attitude at the frame, if any.
  const std::vector<Track>* track(const CameraFrame& frame, const std::optional<Eigen::Matrix3d>& R_world_cam_gyro);

 private:
  PinholeRadtan camera_;
  double water_mask_below_horizon_deg_;
  FeatureTracker tracker_;
  std::optional<Eigen::Matrix3d> prev_R_world_cam_gyro_;
};

}  // namespace tamar::peers
