// The image front of the map estimators (the peers and tamar): a frame of the camera's size, made
// grey, tracked by our FeatureTracker with the gyro's rotation since the last frame as the
// prediction and our water mask (VoOptions::water_mask_below_horizon_deg): the same tracks as ours.
//
// One FrameTracks can serve several estimators (issue 15: track once, estimate many). The wiring
// hands one instance to estimators whose camera, tracker options, water mask and front-end options
// are equal (FrameTracksKey), so that their front ends give the same attitudes; the first call for
// a frame tracks, the others get the same tracks. A second call for the same frame with another
// attitude is a wiring error and throws std::logic_error (never a silent mix of two estimators'
// inputs). Calls come from one thread.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/estimator/feature_tracker.hpp"
#include "tamar/estimator/water_mask.hpp"
#include "tamar/estimator/front_end.hpp"
#include "tamar/estimator/messages.hpp"

namespace tamar::peers {

/// Everything that decides a FrameTracks' tracks, given the same streams: equal keys, equal tracks.
struct FrameTracksKey {
  PinholeRadtan camera;
  TrackerOptions tracker;
  double water_mask_below_horizon_deg = 0.0;
  FrontEndOptions front_end;  ///< gives the attitude that predicts the tracks and places the mask
  bool operator==(const FrameTracksKey&) const = default;
};

class FrameTracks {
 public:
  FrameTracks(const PinholeRadtan& camera, const TrackerOptions& tracker, double water_mask_below_horizon_deg);

  /// What track() gave for a frame.
  struct Tracked {
    const std::vector<Track>* tracks = nullptr;  ///< nullptr: the frame is invalid or not the camera's size
    bool reused = false;        ///< the tracks of an earlier call for this very frame
    double tracking_ms = 0.0;   ///< wall time the tracking of this frame took (0 when refused)
    /// What this call was spared by another's tracking (ms): its share of the cost alone.
    double sparedMs() const { return reused ? tracking_ms : 0.0; }
  };

  /// The tracks of `frame` (the caller reports it lost when refused). `R_world_cam_gyro`: the front
  /// end's attitude at the frame, if any. Called again for the frame it last tracked (the same time
  /// and image buffer) with the same attitude, it returns those tracks without tracking again; with
  /// another attitude it throws std::logic_error.
  Tracked track(const CameraFrame& frame, const std::optional<Eigen::Matrix3d>& R_world_cam_gyro);

 private:
  PinholeRadtan camera_;
  std::optional<WaterMask> water_mask_;  ///< with water_mask_below_horizon_deg > 0
  FeatureTracker tracker_;
  std::optional<Eigen::Matrix3d> prev_R_world_cam_gyro_;
  // The last call, for reuse.
  bool have_last_ = false;
  TimeNs last_t_ns_ = 0;
  const unsigned char* last_image_data_ = nullptr;  ///< the same frame: same time, same pixels
  std::optional<Eigen::Matrix3d> last_R_world_cam_gyro_;
  Tracked last_;  ///< its `reused` is false: what the tracking call gave
};

}  // namespace tamar::peers
