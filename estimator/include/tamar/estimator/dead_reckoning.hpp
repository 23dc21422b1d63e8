// The dead-reckoning baseline ("deadreckoning"): the gyro heading of the camera plus the crab angle
// and speed over ground of the last GPS fixes, with no images. It is exactly the motion prior of
// the `paper` estimator (FrontEnd::predict), alone: every visual estimator must beat it for its
// images to earn their keep (`vision_gain` in metrics.json).
//
// One PoseEstimate per frame, the image is not read:
//  - initialising: no orientation yet, heading not aligned, or no position to start from;
//  - gps_anchored: a valid fix is recent: position = the fix, extrapolated by the GPS velocity;
//  - tracking: GPS lost, the position is carried by the dead-reckoned step;
//  - degraded: GPS lost and no direction of travel known yet: the position is held;
//  - lost: a frame with a bad or out-of-order timestamp; the last pose is repeated.
#pragma once

#include <cstddef>
#include <string>

#include "tamar/estimator/front_end.hpp"
#include "tamar/estimator/odometry.hpp"

namespace tamar {

struct DeadReckoningOptions {
  FrontEndOptions front_end;
  /// The boat stays on the water: during an outage the camera height is held at its height at
  /// the last anchored frame (as the `paper` prior does).
  bool hold_height = true;

  void validate() const { front_end.validate(); }
};

struct DeadReckoningStats {
  std::size_t frames = 0;
  std::size_t bad_frames = 0;      ///< negative or out-of-order timestamp: status lost
  std::size_t reanchors = 0;       ///< GPS regained after dead-reckoned frames
  double last_reanchor_jump_m = 0.0;  ///< dead-reckoning error revealed at the last re-anchor
};

class DeadReckoning : public Odometry {
 public:
  explicit DeadReckoning(DeadReckoningOptions options = {});

  std::string name() const override { return "deadreckoning"; }
  void addImu(const ImuSample& sample) override { front_end_.addImu(sample); }
  void addGps(const GpsFix& fix, const Eigen::Vector3d& p_gps_in_world_m) override;
  PoseEstimate addFrame(const CameraFrame& frame) override;

  const DeadReckoningStats& stats() const { return stats_; }
  const FrontEnd& frontEnd() const { return front_end_; }

 private:
  PoseEstimate emit(TimeNs t, const Eigen::Matrix3d& R_world_cam, const Eigen::Vector3d& p, TrackingStatus st);

  DeadReckoningOptions options_;
  FrontEnd front_end_;
  PoseEstimate last_pose_;
  bool have_position_ = false;     ///< last_pose_ holds a position (anchored or dead-reckoned)
  bool last_anchored_ = false;
  bool had_dr_frames_ = false;
  TimeNs last_frame_t_ = -1;
  DeadReckoningStats stats_;
};

}  // namespace tamar
