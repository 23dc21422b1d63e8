// The Simulator's event stream: bit-identical for a seed and different for another, time
// ordered, at the configured rates, with the GPS outage (RMC status V), camera poses from the
// extrinsic, the legacy sample-and-hold log, and gravity on SiIMU02 axis 1.
#include <gtest/gtest.h>

#include <cstring>
#include <map>

#include "tamar/wire/nmea.hpp"
#include "tamar/sim/simulator.hpp"

namespace tamar::sim {
namespace {
using namespace tamar::wire;

Scenario shortScenario(std::vector<std::string> extra = {}) {
  std::vector<std::string> o{"duration_s=6", "outage.start_s=3"};
  o.insert(o.end(), extra.begin(), extra.end());
  // Still water at one speed: the sensor mechanics against a known speed over ground.
  return loadScenario(builtinScenarioPath("halton_quay_still"), o);
}

// Serialises everything an event carries, bit for bit.
struct Bytes {
  std::string b;
  template <typename T>
  void add(const T& v) {
    b.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void add(const Eigen::Isometry3d& T) { b.append(reinterpret_cast<const char*>(T.matrix().data()), 16 * sizeof(double)); }
  void add(const Eigen::Vector3d& v) { b.append(reinterpret_cast<const char*>(v.data()), 3 * sizeof(double)); }
};

std::string streamBytes(const Scenario& s, std::map<int, int>* counts = nullptr) {
  Simulator sim(s);
  Bytes out;
  while (auto e = sim.next()) {
    out.add(static_cast<int>(e->index()));
    out.add(eventTime(*e));
    if (counts) ++(*counts)[static_cast<int>(e->index())];
    std::visit(
        [&](const auto& ev) {
          using T = std::decay_t<decltype(ev)>;
          if constexpr (std::is_same_v<T, TruthEvent>) {
            out.add(ev.state.T_world_body);
            out.add(ev.state.v_body_in_world_mps);
            out.add(ev.state.omega_body_radps);
            out.add(ev.state.f_com_world_mps2);
          } else if constexpr (std::is_same_v<T, ImuEvent>) {
            const auto raw = encodeSiimu02(ev.raw);
            out.b.append(reinterpret_cast<const char*>(raw.data()), raw.size());
            out.add(ev.true_gyro_radps);
          } else if constexpr (std::is_same_v<T, GpsEvent>) {
            out.b += ev.nmea;
            out.add(ev.measurement.p_measured_in_world_m);
          } else if constexpr (std::is_same_v<T, CameraEvent>) {
            out.add(ev.frame_id);
            out.add(ev.T_world_cam);
          }
        },
        *e);
  }
  return out.b;
}

TEST(Simulator, SameSeedGivesBitIdenticalStreamsAndAnotherSeedDiffers) {
  const std::string a = streamBytes(shortScenario());
  const std::string b = streamBytes(shortScenario());
  const std::string c = streamBytes(shortScenario({"seed=2"}));
  ASSERT_GT(a.size(), 10000U);
  EXPECT_TRUE(a == b);
  EXPECT_FALSE(a == c);
}

TEST(Simulator, EventsAreTimeOrderedAtTheirRates) {
  std::map<int, int> counts;
  const Scenario s = shortScenario();
  Simulator sim(s);
  TimeNs last = -1;
  std::uint64_t expected_frame = 0;
  std::uint32_t expected_seq = 0;
  while (auto e = sim.next()) {
    const TimeNs t = eventTime(*e);
    EXPECT_GE(t, last);
    last = t;
    ++counts[static_cast<int>(e->index())];
    if (auto* cam = std::get_if<CameraEvent>(&*e)) {
      EXPECT_EQ(cam->frame_id, expected_frame++);
    }
    if (auto* imu = std::get_if<ImuEvent>(&*e)) {
      EXPECT_EQ(imu->sample.sequence, expected_seq++);
      EXPECT_EQ(imu->raw.count, static_cast<std::uint16_t>(imu->sample.sequence));
      std::string why;
      EXPECT_TRUE(imu->sample.valid(&why)) << why;
    }
    if (auto* gps = std::get_if<GpsEvent>(&*e)) {
      std::string why;
      EXPECT_TRUE(gps->measurement.fix.valid(&why)) << why;
    }
  }
  EXPECT_LE(last, secondsToNs(s.duration_s));
  EXPECT_NEAR(counts[1], 250 * 6, 2);  // IMU
  EXPECT_NEAR(counts[4], 20 * 6, 1);   // camera
  EXPECT_NEAR(counts[3], 6, 1);        // GPS
  EXPECT_NEAR(counts[0], 100 * 6, 1);  // truth
  EXPECT_EQ(counts[2], 0);             // legacy log off by default
}

TEST(Simulator, GpsFixesFollowTruthThenTheOutageReportsStatusV) {
  Simulator sim(shortScenario({"gps.horizontal_noise_m=1.5"}));
  int valid = 0, invalid = 0;
  while (auto e = sim.next()) {
    auto* g = std::get_if<GpsEvent>(&*e);
    if (!g) continue;
    const GpsMeasurement& m = g->measurement;
    EXPECT_EQ(g->t_arrival_ns - m.fix.t_ns, secondsToNs(0.12));  // latency
    NmeaParser p;
    std::vector<NmeaSentence> out;
    std::vector<NmeaError> errors;
    p.feed(g->nmea, out, &errors);
    ASSERT_TRUE(errors.empty());
    ASSERT_EQ(out.size(), 3U);
    ASSERT_TRUE(out[1].rmc);
    if (nsToSeconds(m.fix.t_ns) < 3.0) {
      ++valid;
      EXPECT_TRUE(m.fix.fix_valid);
      EXPECT_TRUE(out[1].rmc->status_valid);
      EXPECT_LT((m.p_measured_in_world_m - m.p_antenna_in_world_m).head<2>().norm(), 8.0);
      // The NMEA position is the measured ENU position in WGS84.
      const Eigen::Vector3d back =
          sim.plane().toEnu({out[1].rmc->latitude_deg, out[1].rmc->longitude_deg, m.fix.altitude_m});
      EXPECT_LT((back - m.p_measured_in_world_m).head<2>().norm(), 0.05);
      EXPECT_NEAR(m.fix.speed_over_ground_mps, 6.0 * 1852 / 3600, 0.3);
    } else {
      ++invalid;
      EXPECT_TRUE(m.in_scheduled_outage);
      EXPECT_FALSE(m.fix.fix_valid);
      EXPECT_FALSE(out[1].rmc->status_valid);
    }
  }
  EXPECT_GE(valid, 2);
  EXPECT_GE(invalid, 2);
}

TEST(Simulator, CameraPoseIsTheBodyPoseTimesTheExtrinsicLookingToPort) {
  Simulator sim(shortScenario());
  int n = 0;
  while (auto e = sim.next()) {
    auto* c = std::get_if<CameraEvent>(&*e);
    if (!c) continue;
    ++n;
    EXPECT_TRUE(c->T_world_cam.isApprox(c->T_world_body * sim.T_body_cam(), 1e-12));
    // The optical axis points to port: left of the heading, roughly horizontal.
    const Eigen::Vector3d axis = c->T_world_cam.linear().col(2);
    const Eigen::Vector3d left = c->T_world_body.linear().col(1);
    EXPECT_GT(axis.dot(left), 0.99);
    EXPECT_LT(std::fabs(axis.z()), 0.1);
  }
  EXPECT_GT(n, 100);
  EXPECT_EQ(sim.intrinsics().width_px, 800);
  EXPECT_EQ(sim.intrinsics().height_px, 600);
}

TEST(Simulator, FlatWaterImuReadsGravityOnSiimuAxisOne) {
  Simulator sim(shortScenario({"waves.significant_height_m=0"}));
  double sum[3] = {0, 0, 0};
  int n = 0;
  while (auto e = sim.next()) {
    auto* i = std::get_if<ImuEvent>(&*e);
    if (!i || i->sample.t_ns < secondsToNs(1.0)) continue;
    for (int k = 0; k < 3; ++k) sum[k] += i->raw.accel_g[k];
    ++n;
  }
  EXPECT_NEAR(sum[0] / n, 1.0, 0.01);
  EXPECT_NEAR(sum[1] / n, 0.0, 0.01);
  EXPECT_NEAR(sum[2] / n, 0.0, 0.01);
}

TEST(Simulator, LegacyLogSamplesAndHoldsWithDuplicatesAndSkips) {
  Simulator sim(shortScenario({"imu.legacy_log=true"}));
  int legacy = 0, duplicates = 0, skips = 0;
  std::optional<std::uint16_t> last;
  while (auto e = sim.next()) {
    auto* l = std::get_if<ImuLegacyEvent>(&*e);
    if (!l) continue;
    ++legacy;
    EXPECT_LE(l->sample.t_ns, l->t_ns);
    if (last) {
      const auto step = static_cast<std::uint16_t>(l->raw.count - *last);
      if (step == 0) ++duplicates;
      if (step > 1) ++skips;
    }
    last = l->raw.count;
  }
  EXPECT_NEAR(legacy, 6.0 / 0.0075, 2);  // the recorder's 7.5 ms timer
  EXPECT_EQ(duplicates, 0);              // 133 Hz < 250 Hz: never the same message twice...
  EXPECT_GT(skips, 100);                 // ...but many skipped
}

}  // namespace
}  // namespace tamar::sim
