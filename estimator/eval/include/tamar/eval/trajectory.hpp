// A trajectory as the evaluation reads it: stamped positions and (when the file has them)
// orientations of a body in a world frame. Plain structs; math on them as free functions.
//
// Frames follow docs/conventions.md: `p_body_in_world_m` is the body origin in the world frame
// (metres), `q_world_body` the Hamilton quaternion rotating body coordinates into world.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "tamar/estimator/messages.hpp"
#include "tamar/estimator/odometry.hpp"

namespace tamar::eval {

/// One pose of a trajectory.
struct StampedPose {
  TimeNs t_ns = 0;                                              ///< time on the file's clock
  Eigen::Vector3d p_body_in_world_m = Eigen::Vector3d::Zero();  ///< position (m)
  Eigen::Quaterniond q_world_body = Eigen::Quaterniond::Identity();  ///< orientation (unit)
};

/// A sequence of poses, non-decreasing in time when `has_timestamps`.
struct Trajectory {
  std::string source;            ///< where it came from (file name), for messages
  bool has_timestamps = true;    ///< false for KITTI without a times file: pair by index
  bool has_orientation = true;   ///< false for GPS fixes: rotation metrics are skipped
  /// Poses whose timestamp equals the previous one (real files have them, e.g. evo's V102.txt);
  /// kept, as evo keeps them, and counted so that a caller can report them.
  std::size_t repeated_timestamps = 0;
  std::vector<StampedPose> poses;
};

/// One pose of the frame a trajectory tracks, from its T_world_frame. "body" in StampedPose is
/// that frame: the camera for the estimators' poses (PoseEstimate::T_world_cam) and for the
/// true camera track tamar run scores them against.
StampedPose stampedPose(TimeNs t_ns, const Eigen::Isometry3d& T_world_frame);

/// An estimator's poses as the trajectory of its camera, named `source`.
Trajectory cameraTrajectory(const std::string& source, const std::vector<PoseEstimate>& poses);

/// Positions as a 3xN matrix (column k = pose k).
Eigen::Matrix3Xd positions(const Trajectory& traj);

/// Cumulative distance travelled (m) along the positions, starting at 0; one entry per pose.
std::vector<double> distanceTravelled(const Trajectory& traj);

/// Total path length (m).
double pathLength(const Trajectory& traj);

/// A closed time interval [begin, end] (ns).
struct TimeWindow {
  TimeNs begin_ns = 0;
  TimeNs end_ns = 0;
};

/// Parses "T0:T1" (seconds, decimal, on the files' clock) into a window; throws
/// std::invalid_argument naming the text when it is malformed or T1 <= T0.
TimeWindow parseTimeWindow(const std::string& text);

/// The poses of `traj` with t in [window.begin_ns, window.end_ns]. Requires timestamps.
Trajectory cropToWindow(const Trajectory& traj, const TimeWindow& window);

/// The time interval both trajectories cover, or nullopt when they do not overlap.
std::optional<TimeWindow> commonTimeInterval(const Trajectory& a, const Trajectory& b);

}  // namespace tamar::eval
