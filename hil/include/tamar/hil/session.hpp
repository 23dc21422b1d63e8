// A bench session: three sources in, one estimator and (optionally) a recorder out.
//   - live (any real or emitted source): one reader thread per source; a small reorder buffer
//     hands messages to the estimator in the order they left their sensors (IMU and frames by
//     stamp, GPS by epoch + latency: as the simulator orders them), bounded by a window; a status line
//     is printed every second. The recorder keeps the order the estimator got them in
//     (arrival.csv);
//   - replay (all sources are logs): messages follow a recorded arrival order when one is given
//     (so a live run replays to the identical result), else they are merged by timestamp. Either
//     way the result does not depend on the machine's speed (deterministic).
// GPS fixes are converted to the world ENU frame about `origin` (default: the first valid fix).
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tamar/estimator/odometry.hpp"
#include "tamar/hil/dispatcher.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/hil/sources.hpp"
#include "tamar/wire/geodesy.hpp"

namespace tamar::hil {

struct SessionOptions {
  std::optional<wire::GeodeticPoint> origin;  ///< world ENU origin; default the first valid fix
  double duration_s = 0.0;                    ///< live: stop after this long (0 = until the sources end)
  int idle_timeout_ms = 5000;                 ///< live: a source silent this long is reported (and the run ends when all are)
  bool status_line = false;                   ///< live: print a status line to stderr every second
  /// live: the reorder buffer's window. Messages are handed over in the order they left their
  /// sensors (IMU and frames by stamp, GPS fixes by arrival), each once the live IMU and camera
  /// streams have passed it or once it is this old; 0 = plain arrival order.
  int reorder_window_ms = 500;
  /// live: the GPS receiver's latency (epoch to output, ms) when known (a calibration: the
  /// simulator's `gps.latency_s`); < 0 = unknown, fixes are then ordered by their arrival.
  double gps_latency_ms = -1.0;
  /// live, with a known GPS latency: everything waits this long past its key, so a fix that
  /// the transport (gpsd, a loaded machine) delays that much still comes in order.
  int gps_transport_allowance_ms = 200;
  /// replay: hand messages over in this order (a live recording's arrival.csv) instead of merging
  /// by timestamp. A row that does not match the next message of its stream is reported in
  /// SessionResult::warnings and the rest is merged by timestamp.
  std::vector<ArrivalRow> replay_order;
  void validate() const;
};

struct SessionResult {
  std::vector<PoseEstimate> poses;  ///< the first estimator's (estimators[0].poses)
  std::vector<EstimatorFeed> estimators;  ///< per estimator, in the order given: poses, statuses, frame times
  std::vector<std::pair<TimeNs, Eigen::Vector3d>> gps_track_world;  ///< valid fixes in ENU
  std::uint64_t imu = 0, gps = 0, frames = 0;
  std::vector<std::pair<std::string, SourceCounters>> counters;
  std::vector<std::string> warnings;  ///< e.g. "camera silent for 5000 ms"
  std::uint64_t replayed_in_recorded_order = 0;  ///< replay: messages handed over as arrival.csv says
  std::uint64_t reordered = 0;           ///< live: messages handed over in another order than they arrived
  std::uint64_t released_by_window = 0;  ///< live: handed over because the window ran out (a stream lagged more)
  std::uint64_t out_of_order = 0;        ///< live: arrived after a later one had been handed over
  double max_reorder_wait_ms = 0.0;      ///< live: the longest a message waited in the buffer
};

/// Any source may be null (not used). Every estimator gets every message, in one order, through
/// one EventDispatcher (dispatcher.hpp); the recorder, when given, gets every message too.
SessionResult runReplay(CameraSource* camera, ImuSource* imu, GpsSource* gps, const std::vector<Odometry*>& estimators,
                        Recorder* recorder, const SessionOptions& options = {});
SessionResult runLive(CameraSource* camera, ImuSource* imu, GpsSource* gps, const std::vector<Odometry*>& estimators,
                      Recorder* recorder, const SessionOptions& options, const std::atomic<bool>* stop = nullptr);
/// One estimator.
SessionResult runReplay(CameraSource* camera, ImuSource* imu, GpsSource* gps, Odometry& odometry, Recorder* recorder,
                        const SessionOptions& options = {});
SessionResult runLive(CameraSource* camera, ImuSource* imu, GpsSource* gps, Odometry& odometry, Recorder* recorder,
                      const SessionOptions& options, const std::atomic<bool>* stop = nullptr);

}  // namespace tamar::hil
