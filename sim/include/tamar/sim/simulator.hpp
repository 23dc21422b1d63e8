// The Simulator: steps the physics on the one nanosecond clock and yields a time-ordered stream
// of events — truth, IMU samples (with their raw SiIMU02 messages), the optional legacy 150 Hz
// log, GPS fixes (with ENU position and NMEA sentences) and camera triggers (with the true
// camera pose). The scenario runner (tools) and the HIL emitters consume this stream.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <queue>
#include <string>
#include <variant>
#include <vector>

#include "tamar/sim/boat.hpp"
#include "tamar/sim/clock.hpp"
#include "tamar/wire/geodesy.hpp"
#include "tamar/wire/nmea.hpp"
#include "tamar/sim/scenario.hpp"
#include "tamar/sim/sensors.hpp"
#include "tamar/wire/siimu02.hpp"
#include "tamar/sim/wave_field.hpp"

namespace tamar::sim {

struct TruthEvent {
  BoatState state;
};

struct ImuEvent {
  ImuSample sample;     ///< decoded from `raw`, in the right-handed imu frame (kImuBody)
  wire::Siimu02Message raw;   ///< what the unit sends (left-handed axes, deg/s, g); wire::encodeSiimu02 gives the bytes
  Eigen::Vector3d true_gyro_radps = Eigen::Vector3d::Zero();   ///< truth at the mounting, imu frame
  Eigen::Vector3d true_accel_mps2 = Eigen::Vector3d::Zero();
};

/// The paper's recorder: the latest message, re-sampled by a timer (duplicates and skips).
struct ImuLegacyEvent {
  TimeNs t_ns = 0;      ///< when the recorder's timer fired
  ImuSample sample;     ///< the held sample (its own t_ns is the message's)
  wire::Siimu02Message raw;
};

struct GpsEvent {
  TimeNs t_arrival_ns = 0;  ///< when the sentences arrive (epoch + latency)
  GpsMeasurement measurement;  ///< fix (t_ns = epoch), measured and true ENU position
  std::string nmea;            ///< GGA + RMC + VTG, CR LF terminated
};

struct CameraEvent {
  TimeNs t_ns = 0;          ///< mid-exposure
  std::uint64_t frame_id = 0;
  double exposure_s = 0.0;
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();
};

using SimEvent = std::variant<TruthEvent, ImuEvent, ImuLegacyEvent, GpsEvent, CameraEvent>;

/// The instant an event happens on the clock (arrival for GPS).
TimeNs eventTime(const SimEvent& e);

class Simulator {
 public:
  explicit Simulator(const Scenario& scenario);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  /// The next event in time order, or nullopt once the scenario's duration is over.
  std::optional<SimEvent> next();

  const Scenario& scenario() const { return scenario_; }
  const WaveField& waves() const { return *waves_; }
  /// The tidal stream and the wind the boat sails in (zero fields in still water and calm air).
  const TidalStream& current() const { return *current_; }
  const Wind& wind() const { return *wind_; }
  const wire::LocalTangentPlane& plane() const { return plane_; }
  const PinholeRadtan& intrinsics() const { return scenario_.camera.intrinsics; }
  Eigen::Isometry3d T_body_cam() const { return scenario_.camera.T_body_cam(); }
  Eigen::Isometry3d T_body_imu() const { return imu_->T_body_imu(); }
  /// The IMU model (its current biases are the ground truth a dataset states).
  const ImuModel& imuModel() const { return *imu_; }
  /// Truth at the latest physics step.
  const BoatState& physicsState() const { return boat_->state(); }
  /// NMEA options the GPS sentences are encoded with (talker, UTC at time 0, geoid separation).
  const wire::NmeaEncodeOptions& nmeaOptions() const { return nmea_; }

 private:
  BoatState truthAt(TimeNs t_ns);

  Scenario scenario_;
  wire::LocalTangentPlane plane_;
  std::unique_ptr<WaveField> waves_;
  std::unique_ptr<TidalStream> current_;
  std::unique_ptr<Wind> wind_;
  std::unique_ptr<Boat> boat_;
  std::unique_ptr<ImuModel> imu_;
  std::unique_ptr<GpsModel> gps_;
  wire::NmeaEncodeOptions nmea_;
  BoatState prev_;
  TimeNs end_ns_;
  PeriodicSchedule truth_sched_, imu_sched_, legacy_sched_, gps_sched_, cam_sched_;
  std::uint16_t imu_count_ = 0;
  std::optional<ImuEvent> last_imu_;
  struct Pending {
    TimeNs t_ns;
    std::uint64_t order;
    GpsEvent event;
    bool operator>(const Pending& o) const { return t_ns != o.t_ns ? t_ns > o.t_ns : order > o.order; }
  };
  std::priority_queue<Pending, std::vector<Pending>, std::greater<>> pending_;
  std::uint64_t pending_order_ = 0;
};

}  // namespace tamar::sim
