// A bench session: three sources in, one estimator and (optionally) a recorder out.
//   - replay (all sources are logs): messages are merged by timestamp, so the result does not
//     depend on the machine's speed (deterministic);
//   - live (any real or emitted source): one reader thread per source, messages are handed to
//     the estimator in arrival order, a status line is printed every second.
// GPS fixes are converted to the world ENU frame about `origin` (default: the first valid fix).
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tamar/estimator/odometry.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/hil/sources.hpp"
#include "tamar/sim/geodesy.hpp"

namespace tamar::hil {

struct SessionOptions {
  std::optional<sim::GeodeticPoint> origin;  ///< world ENU origin; default the first valid fix
  double duration_s = 0.0;                    ///< live: stop after this long (0 = until the sources end)
  int idle_timeout_ms = 5000;                 ///< live: a source silent this long is reported (and the run ends when all are)
  bool status_line = false;                   ///< live: print a status line to stderr every second
  void validate() const;
};

struct SessionResult {
  std::vector<PoseEstimate> poses;
  std::vector<std::pair<TimeNs, Eigen::Vector3d>> gps_track_world;  ///< valid fixes in ENU
  std::uint64_t imu = 0, gps = 0, frames = 0;
  std::vector<std::pair<std::string, SourceCounters>> counters;
  std::vector<std::string> warnings;  ///< e.g. "camera silent for 5000 ms"
};

/// Any source may be null (not used). The recorder, when given, gets every message.
SessionResult runReplay(CameraSource* camera, ImuSource* imu, GpsSource* gps, Odometry& odometry, Recorder* recorder,
                        const SessionOptions& options = {});
SessionResult runLive(CameraSource* camera, ImuSource* imu, GpsSource* gps, Odometry& odometry, Recorder* recorder,
                      const SessionOptions& options, const std::atomic<bool>* stop = nullptr);

/// TUM trajectory: "t_s x y z qx qy qz qw" of T_world_cam per pose.
void writeTum(const std::string& path, const std::vector<PoseEstimate>& poses);

}  // namespace tamar::hil
