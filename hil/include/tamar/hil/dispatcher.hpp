// The one event dispatcher of `tamar run`, `tamar hil` and `tamar replay`: each sensor message
// goes to the recorder (when there is one) and to every estimator, in the order it is given;
// each estimator's poses, status counts and the wall time of each addFrame are kept. The order
// is the caller's: the simulator's (tamar run), the live reorder buffer's (ReorderBuffer below,
// tamar hil) or a recorded arrival order / timestamp merge (tamar replay): session.hpp.
//
// A fix given without a world position is converted to ENU about `origin` (default: the first
// valid fix, which the recorder is then told); the simulator passes its own position.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "tamar/estimator/odometry.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/wire/geodesy.hpp"

namespace tamar::hil {

/// What one estimator gave, frame by frame.
struct EstimatorFeed {
  Odometry* odometry = nullptr;
  std::vector<PoseEstimate> poses;           ///< one per frame
  std::vector<double> frame_ms;              ///< wall time of each addFrame (ms)
  std::map<std::string, int> status_counts;  ///< frames per TrackingStatus name
};

class EventDispatcher {
 public:
  struct Options {
    std::optional<wire::GeodeticPoint> origin;  ///< world ENU origin; default the first valid fix
    bool record_frames = true;                 ///< frames to the recorder too (tamar run: --frames)
  };
  /// `estimators` must outlive the dispatcher; `recorder` may be null.
  EventDispatcher(const std::vector<Odometry*>& estimators, Recorder* recorder, const Options& options);

  void imu(const ImuSample& s, TimeNs arrival_ns = kArrivalUnknown);
  /// A fix whose world position is computed here, about the origin.
  void gps(const GpsFix& f, TimeNs arrival_ns = kArrivalUnknown);
  /// A fix with its world position known (the simulator's measurement).
  void gps(const GpsFix& f, const Eigen::Vector3d& p_gps_in_world_m, TimeNs arrival_ns = kArrivalUnknown);
  void frame(const CameraFrame& f, TimeNs arrival_ns = kArrivalUnknown);

  const std::vector<EstimatorFeed>& feeds() const { return feeds_; }
  std::vector<EstimatorFeed> takeFeeds() { return std::move(feeds_); }
  /// Valid fixes in world ENU (those converted here; empty before the origin is known).
  const std::vector<std::pair<TimeNs, Eigen::Vector3d>>& gpsTrackWorld() const { return gps_track_world_; }
  std::uint64_t imuCount() const { return imu_; }
  std::uint64_t gpsCount() const { return gps_; }
  std::uint64_t frameCount() const { return frames_; }

 private:
  void feedGps(const GpsFix& f, const Eigen::Vector3d& p_gps_in_world_m);

  std::vector<EstimatorFeed> feeds_;
  Recorder* recorder_;
  bool record_frames_;
  std::optional<wire::LocalTangentPlane> plane_;
  std::vector<std::pair<TimeNs, Eigen::Vector3d>> gps_track_world_;
  std::uint64_t imu_ = 0, gps_ = 0, frames_ = 0;
};

/// A message on its way to the dispatcher, with when its reader got it.
using SensorMessage = std::variant<CameraFrame, ImuSample, GpsFix>;
struct ArrivedMessage {
  SensorMessage msg;
  TimeNs arrival_ns = kArrivalUnknown;
};

/// Hands `m` to the matching EventDispatcher call, with its arrival time.
void dispatch(EventDispatcher& d, const ArrivedMessage& m);

/// The live reorder buffer: messages are keyed by the instant they left their sensor (IMU samples
/// and frames at their stamps, GPS fixes at epoch + the receiver's latency when it is known, else
/// at their arrival) and released once every live IMU / camera stream has passed that key and,
/// with a known GPS latency, `gps_transport_allowance_ms` has passed since it (a fix delayed that
/// much still gets in), or once it is `window_ms` old. So transport delays (a loaded machine, a
/// frame's transfer, gpsd) do not reorder what the estimators see, and a frame never comes before
/// the gyro samples around it. Ties: IMU, GPS, frame (the replay merge's rule). window_ms 0 =
/// plain arrival order.
class ReorderBuffer {
 public:
  struct Options {
    int window_ms = 500;
    double gps_latency_ms = -1.0;       ///< < 0: unknown, fixes are keyed by their arrival
    int gps_transport_allowance_ms = 200;
    bool camera_present = true, imu_present = true, gps_present = true;
  };
  /// Which live streams have ended (they are no longer waited for).
  struct Ended {
    bool camera = false, imu = false, gps = false;
  };
  struct Stats {
    std::uint64_t reordered = 0;           ///< handed over in another order than they arrived
    std::uint64_t released_by_window = 0;  ///< handed over because the window ran out
    std::uint64_t out_of_order = 0;        ///< arrived after a later one had been handed over
    double max_wait_ms = 0.0;              ///< the longest a message waited
  };

  explicit ReorderBuffer(const Options& options);
  void accept(ArrivedMessage a);
  /// Hands every message that is due at `now_ns` (every one when `all`) to `d`.
  void release(EventDispatcher& d, TimeNs now_ns, const Ended& ended, bool all);
  const Stats& stats() const { return stats_; }

 private:
  struct Pending {
    TimeNs key;
    int rank;
    std::uint64_t seq;
    ArrivedMessage a;
  };
  /// The key below which every message may go now.
  TimeNs watermark(TimeNs now_ns, const Ended& ended) const;

  Options options_;
  TimeNs window_ns_, gps_latency_ns_, gps_allowance_ns_;
  std::vector<Pending> buffer_;
  std::uint64_t seq_ = 0, dispatched_seq_ = 0;
  enum Stream { kCamera = 0, kImu = 1 };
  TimeNs last_key_[2] = {INT64_MIN, INT64_MIN};   ///< per live stream: the latest key
  TimeNs last_seen_[2] = {INT64_MIN, INT64_MIN};  ///< and when it last delivered
  TimeNs first_arrival_ = INT64_MIN, last_dispatched_key_ = INT64_MIN;
  Stats stats_;
};

}  // namespace tamar::hil
