#include "tamar/sim/simulator.hpp"

#include <limits>

#include "tamar/wire/nmea.hpp"

namespace tamar::sim {
namespace {

/// What is due next in Simulator::next, in its tie order.
enum class Due { kTruth, kImu, kLegacyImu, kGpsEpoch, kCamera };
constexpr int kDueCount = 5;

enum Stream : std::uint64_t { kWaves = 1, kBoat, kImu, kGps, kTruthClock, kImuClock, kLegacyClock, kGpsClock, kCamClock, kCurrent, kWind };

SensorTiming legacyTiming(const ImuOptions& o) { return SensorTiming{o.legacy_log_rate_hz, 0.0, 0.0}; }
SensorTiming truthTiming(double rate_hz) { return SensorTiming{rate_hz, 0.0, 0.0}; }

}  // namespace

TimeNs eventTime(const SimEvent& e) {
  return std::visit(
      [](const auto& ev) -> TimeNs {
        using T = std::decay_t<decltype(ev)>;
        if constexpr (std::is_same_v<T, TruthEvent>) return ev.state.t_ns;
        else if constexpr (std::is_same_v<T, ImuEvent>) return ev.sample.t_ns;
        else if constexpr (std::is_same_v<T, GpsEvent>) return ev.t_arrival_ns;
        else return ev.t_ns;
      },
      e);
}

Simulator::Simulator(const Scenario& scenario)
    : scenario_(scenario),
      plane_(scenario.origin),
      end_ns_(secondsToNs(scenario.duration_s)),
      truth_sched_(truthTiming(scenario.truth_rate_hz), streamSeed(scenario.seed, kTruthClock)),
      imu_sched_(scenario.imu.timing, streamSeed(scenario.seed, kImuClock)),
      legacy_sched_(legacyTiming(scenario.imu), streamSeed(scenario.seed, kLegacyClock)),
      gps_sched_(scenario.gps.timing, streamSeed(scenario.seed, kGpsClock)),
      cam_sched_(scenario.camera.timing, streamSeed(scenario.seed, kCamClock)) {
  scenario_.validate();
  waves_ = std::make_unique<WaveField>(scenario_.waves, streamSeed(scenario_.seed, kWaves));
  current_ = std::make_unique<TidalStream>(scenario_.current, scenario_.route.waypoints_enu_m,
                                           streamSeed(scenario_.seed, kCurrent));
  wind_ = std::make_unique<Wind>(scenario_.wind, streamSeed(scenario_.seed, kWind));
  boat_ = std::make_unique<Boat>(scenario_.boat, scenario_.route, *waves_, scenario_.physics_step_s,
                                 streamSeed(scenario_.seed, kBoat), current_.get(), wind_.get());
  imu_ = std::make_unique<ImuModel>(scenario_.imu, streamSeed(scenario_.seed, kImu));
  gps_ = std::make_unique<GpsModel>(scenario_.gps, scenario_.outage, plane_, streamSeed(scenario_.seed, kGps));
  nmea_.talker = scenario_.gps.talker;
  nmea_.geoid_separation_m = scenario_.gps.geoid_separation_m;
  prev_ = boat_->state();
}

Simulator::~Simulator() = default;

BoatState Simulator::truthAt(TimeNs t_ns) {
  while (boat_->state().t_ns < t_ns) {
    prev_ = boat_->state();
    boat_->step();
  }
  return interpolate(prev_, boat_->state(), t_ns);
}

std::optional<SimEvent> Simulator::next() {
  const TimeNs half_exposure = secondsToNs(scenario_.camera.exposure_s / 2.0);
  constexpr TimeNs kNever = std::numeric_limits<TimeNs>::max();
  while (true) {
    // Candidates in a fixed tie order: truth, imu, legacy log, gps epoch, camera (the order of Due).
    const TimeNs t[kDueCount] = {truth_sched_.next(), imu_sched_.next(),
                                 scenario_.imu.legacy_log ? legacy_sched_.next() : kNever, gps_sched_.next(),
                                 cam_sched_.next() + half_exposure};
    int first = 0;
    for (int i = 1; i < kDueCount; ++i)
      if (t[i] < t[first]) first = i;
    const Due due = static_cast<Due>(first);
    const TimeNs t_min = t[first];
    if (!pending_.empty() && pending_.top().t_ns <= t_min) {
      if (pending_.top().t_ns > end_ns_) return std::nullopt;
      GpsEvent ev = pending_.top().event;
      pending_.pop();
      return ev;
    }
    if (t_min > end_ns_) return std::nullopt;
    const BoatState s = truthAt(t_min);
    switch (due) {
      case Due::kTruth:
        truth_sched_.advance();
        return TruthEvent{s};
      case Due::kImu: {
        imu_sched_.advance();
        ImuEvent ev;
        ev.raw = imu_->measure(s, imu_count_);
        ev.sample = wire::toImuSample(ev.raw, s.t_ns, imu_count_);
        imu_->truthAtMounting(s, ev.true_gyro_radps, ev.true_accel_mps2);
        ++imu_count_;
        last_imu_ = ev;
        return ev;
      }
      case Due::kLegacyImu:
        legacy_sched_.advance();
        if (last_imu_) return ImuLegacyEvent{t_min, last_imu_->sample, last_imu_->raw};
        break;
      case Due::kGpsEpoch: {
        gps_sched_.advance();
        GpsEvent ev;
        ev.measurement = gps_->measure(s);
        ev.t_arrival_ns = s.t_ns + secondsToNs(scenario_.gps.latency_s);
        ev.nmea = wire::encodeGga(ev.measurement.fix, nmea_) + wire::encodeRmc(ev.measurement.fix, nmea_) +
                  wire::encodeVtg(ev.measurement.fix, nmea_);
        pending_.push(Pending{ev.t_arrival_ns, pending_order_++, std::move(ev)});
        break;
      }
      case Due::kCamera: {
        CameraEvent ev;
        ev.t_ns = t_min;
        ev.frame_id = cam_sched_.index();
        ev.exposure_s = scenario_.camera.exposure_s;
        ev.T_world_body = s.T_world_body;
        ev.T_world_cam = s.T_world_body * scenario_.camera.T_body_cam();
        cam_sched_.advance();
        return ev;
      }
    }
  }
}

}  // namespace tamar::sim
