// The interface every estimator offers to the wiring layer (tools/, hil/): ours ("paper") and
// the peers ("essential5pt", "opengv2pt"). Feed messages in time order; one pose per frame.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "tamar/estimator/messages.hpp"

namespace tamar {

class Odometry {
 public:
  virtual ~Odometry() = default;

  /// The estimator's short name, as on the command line ("paper", "essential5pt", "opengv2pt").
  virtual std::string name() const = 0;

  /// One IMU sample in the `imu` frame (already mapped through M, docs/conventions.md).
  virtual void addImu(const ImuSample& sample) = 0;

  /// One GPS fix; `p_gps_in_world_m` is its position in the world ENU frame (the wiring layer
  /// converts WGS84 with the scenario's geodetic origin). Invalid fixes are passed on too, so
  /// the estimator sees the outage begin.
  virtual void addGps(const GpsFix& fix, const Eigen::Vector3d& p_gps_in_world_m) = 0;

  /// One camera frame; returns the pose of the camera at the frame's time.
  virtual PoseEstimate addFrame(const CameraFrame& frame) = 0;

  /// Wall time (ms) of work another estimator did for this one's last frame: the tracks they
  /// share (peers::FrameTracks). The wiring adds it to this estimator's own time, so that each
  /// estimator's ms per frame is what it costs alone.
  virtual double reusedWorkMs() const { return 0.0; }
};

}  // namespace tamar
