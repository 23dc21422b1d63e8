// The world under the boat: the tidal stream field (slack at the banks, the axis mean equal to
// speed_mps, the sign flipping across slack water), drift with the stream at zero thrust, leeway
// under a beam wind against a drag balance, the speed profile, the hold at the quay, the IMU
// grades, strict keys with file and line, and determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "tamar/sim/boat.hpp"
#include "tamar/sim/scenario.hpp"
#include "tamar/sim/simulator.hpp"
#include "tamar/sim/world.hpp"

namespace tamar::sim {
namespace {

std::vector<Eigen::Vector2d> straightNorth(double length_m) { return {Eigen::Vector2d(0, 0), Eigen::Vector2d(0, length_m)}; }

WaveField calm() {
  WaveOptions w;
  w.significant_height_m = 0.0;
  return WaveField(w, 1);
}

TEST(TidalStream, SlackAtTheBanksAndFullOnTheAxis) {
  CurrentOptions o;
  o.speed_mps = 1.2;
  o.width_m = 100.0;
  const TidalStream c(o, straightNorth(1000), 5);
  const Eigen::Vector2d axis = c.velocityAt(0.0, 500.0, 0.0);
  EXPECT_NEAR(axis.x(), 0.0, 1e-12);
  EXPECT_NEAR(axis.y(), 1.2, 1e-9);  // tide_time_h 0: the peak along the axis (north)
  EXPECT_NEAR(c.velocityAt(45.0, 500.0, 0.0).norm(), 1.2 * (1.0 - 0.9 * 0.9), 1e-9);
  EXPECT_EQ(c.velocityAt(50.0, 500.0, 0.0).norm(), 0.0);
  EXPECT_EQ(c.velocityAt(-80.0, 500.0, 0.0).norm(), 0.0);
}

TEST(TidalStream, AxisMeanIsTheSpeedWithSeededAlongChannelChanges) {
  CurrentOptions o;
  o.speed_mps = 0.9;
  o.variation = 0.3;
  o.wavelength_m = 150.0;
  const TidalStream a(o, straightNorth(30000), 11), b(o, straightNorth(30000), 12);
  double sum = 0.0, lo = 1e9, hi = 0.0, diff = 0.0;
  int n = 0;
  for (double y = 0; y <= 30000; y += 2.0, ++n) {
    const double v = a.velocityAt(0.0, y, 0.0).y();
    sum += v;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    diff += std::abs(v - b.velocityAt(0.0, y, 0.0).y());
  }
  EXPECT_NEAR(sum / n, 0.9, 0.02);
  EXPECT_GT(hi / lo, 1.5);   // narrows and bends: the stream changes along the channel
  EXPECT_GT(diff / n, 0.05);  // and the seed decides where
}

TEST(TidalStream, SignFlipsAcrossSlackWater) {
  CurrentOptions o;
  o.speed_mps = 1.0;
  o.tide_time_h = 3.0;  // slack is at 12.42 / 4 = 3.105 h
  const TidalStream c(o, straightNorth(1000), 1);
  const double before = c.velocityAt(0, 100, 0.0).y();
  const double after = c.velocityAt(0, 100, 0.2 * 3600.0).y();  // 12 min later
  EXPECT_GT(before, 0.0);
  EXPECT_LT(after, 0.0);
  EXPECT_LT(std::abs(before), 0.06);
  o.tide_time_h = 6.21;  // the peak the other way
  EXPECT_NEAR(TidalStream(o, straightNorth(1000), 1).velocityAt(0, 100, 0).y(), -1.0, 1e-4);
}

TEST(TidalStream, EddiesAreSeededAndOfTheirSize) {
  CurrentOptions o;
  o.turbulence_mps = 0.1;
  const TidalStream c(o, straightNorth(1000), 3), d(o, straightNorth(1000), 3);
  double ss = 0.0;
  int n = 0;
  for (double t = 0; t < 4000; t += 7.0, ++n) {
    const Eigen::Vector2d v = c.velocityAt(0, 200, t);
    ASSERT_EQ(v, d.velocityAt(0, 200, t));
    ss += v.squaredNorm();
  }
  EXPECT_NEAR(std::sqrt(ss / n / 2.0), 0.1, 0.04);
}

TEST(Boat, DriftsWithTheStreamAtZeroThrust) {
  const WaveField waves = calm();
  CurrentOptions o;
  o.speed_mps = 0.8;
  o.width_m = 20000.0;
  const RouteOptions route = [] {
    RouteOptions r;
    r.waypoints_enu_m = {Eigen::Vector2d(0, 0), Eigen::Vector2d(500, 0)};  // east: the stream is on the beam
    r.start_hold_s = 0.01;  // from rest
    return r;
  }();
  const TidalStream stream(o, straightNorth(5000), 2);
  BoatOptions b;
  b.max_thrust_n = 1e-6;  // engines off
  Boat boat(b, route, waves, 0.002, 4, &stream);
  for (int i = 0; i < 40000; ++i) boat.step();  // 80 s
  const Eigen::Vector3d v = boat.state().v_body_in_world_mps;
  EXPECT_NEAR(v.x(), 0.0, 0.03);
  EXPECT_NEAR(v.y(), 0.8, 0.03);
  EXPECT_LT(boat.state().v_water_in_world_mps.norm(), 0.03);
  EXPECT_NEAR(boat.state().current_in_world_mps.y(), 0.8, 1e-3);  // the tide turns slowly
}

TEST(Boat, LeewayUnderABeamWindMatchesADragBalance) {
  const WaveField waves = calm();
  WindOptions wo;
  wo.speed_mps = 8.0;
  wo.direction_deg = 90.0;  // from the east, on the starboard beam of a boat heading north
  const Wind wind(wo, 1);
  RouteOptions route;
  route.waypoints_enu_m = straightNorth(2000);
  route.speed_kn = 6.0;
  BoatOptions b;
  Boat boat(b, route, waves, 0.002, 4, nullptr, &wind);
  double sway = 0.0;
  int n = 0;
  for (int i = 1; i <= 30000; ++i) {  // 60 s, the last 20 averaged
    boat.step();
    if (i < 20000) continue;
    const Eigen::Matrix3d R = boat.state().T_world_body.linear();
    sway += (R.transpose() * boat.state().v_water_in_world_mps).y();
    ++n;
  }
  sway /= n;
  // Balance: 1/2 rho_air C A w^2 = c_lin v + c_quad v^2 (w: the apparent wind across the boat).
  const double f = 0.5 * 1.225 * b.wind_drag_coefficient * b.windage_area_m2 * 8.0 * 8.0;
  const double v = (-b.sway_drag_linear_nspm + std::sqrt(b.sway_drag_linear_nspm * b.sway_drag_linear_nspm +
                                                           4.0 * b.sway_drag_quadratic_ns2pm2 * f)) /
                   (2.0 * b.sway_drag_quadratic_ns2pm2);
  EXPECT_GT(sway, 0.0);  // pushed to port (west), downwind
  EXPECT_NEAR(sway, v, 0.35 * v) << "balance " << v << " m/s";
  EXPECT_GT(std::abs(boat.state().crab_rad), 0.5 * std::atan2(v, 3.0));
}

TEST(Boat, FollowsTheSpeedProfileThroughTheWater) {
  const WaveField waves = calm();
  CurrentOptions o;
  o.speed_mps = 0.3;  // against the boat
  o.tide_time_h = 6.21;
  RouteOptions route;
  route.waypoints_enu_m = {Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 100), Eigen::Vector2d(0, 160), Eigen::Vector2d(0, 320)};
  route.speeds_kn = {6.0, 6.0, 4.0, 4.0};
  route.start_hold_s = 2.0;
  const TidalStream stream(o, route.waypoints_enu_m, 2);
  Boat boat(BoatOptions{}, route, waves, 0.002, 4, &stream);
  double worst = 0.0;
  int checked = 0;
  const Eigen::Vector3d p0 = boat.state().T_world_body.translation();
  for (int i = 1; i <= 90000; ++i) {
    boat.step();
    const auto& s = boat.state();
    if (s.held) {
      ASSERT_EQ(s.T_world_body.translation(), p0);
    }
    const double y = s.T_world_body.translation().y();
    const bool settled = (y > 60 && y < 100) || (y > 220 && y < 310);  // constant command, 10+ s after a change
    if (!settled || i % 50 != 0) continue;
    const double u = (s.T_world_body.linear().transpose() * s.v_water_in_world_mps).x();
    worst = std::max(worst, std::abs(u - s.commanded_speed_mps));
    ++checked;
  }
  EXPECT_GT(checked, 100);
  EXPECT_LT(worst, 0.1);
  EXPECT_GT(boat.state().T_world_body.translation().y(), 310.0);
}

TEST(ImuGrade, SiimuIsTheDefaultAndMemsTheFormerOne) {
  const ImuOptions d;
  EXPECT_NEAR(d.gyroscope_turn_on_bias_radps * 180 / M_PI * 3600, 75.0, 1.0);  // deg/h
  EXPECT_EQ(imuGrade("siimu02").gyroscope_noise_density, d.gyroscope_noise_density);
  EXPECT_EQ(imuGrade("mems").gyroscope_turn_on_bias_radps, 5e-4);
  EXPECT_THROW(imuGrade("fog"), std::invalid_argument);
}

std::string errorOf(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("tamar_test_world_" + name + ".yaml");
  std::ofstream(p) << text;
  try {
    loadScenario(p);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, EveryWorldKeyIsStrictWithFileAndLine) {
  const std::string head = "name: x\nroute:\n  waypoints_enu_m: [[0, 0], [50, 0], [90, 0]]\n";
  struct Case {
    std::string text, key, line, why;
  };
  const std::vector<Case> cases = {
      {"current:\n  speeed_mps: 1\n", "current.speeed_mps", ":6:", "unknown key"},
      {"current:\n  width_m: 1\n", "current.width_m", ":6:", "[5, 20000]"},
      {"current:\n  tide_time_h: 13\n", "current.tide_time_h", ":6:", "M2"},
      {"current:\n  axis_enu_m: [[0, 0]]\n", "current.axis_enu_m", ":6:", "at least 2"},
      {"current:\n  turbulence_tau_s: abc\n", "current.turbulence_tau_s", ":6:", "not a valid number"},
      {"wind:\n  gust_std_mps: -1\n", "wind.gust_std_mps", ":6:", "[0, 15]"},
      {"wind:\n  direction: 10\n", "wind.direction", ":6:", "unknown key"},
      {"boat:\n  windage_area_m2: -2\n", "boat.windage_area_m2", ":6:", "[0, 1000)"},
      {"imu:\n  grade: fog\n", "imu.grade", ":6:", "siimu02 or mems"},
  };
  for (const auto& c : cases) {
    const std::string e = errorOf("case", head + "\n" + c.text);
    EXPECT_NE(e.find("tamar_test_world_case.yaml" + c.line), std::string::npos) << c.key << ": " << e;
    EXPECT_NE(e.find(c.key), std::string::npos) << e;
    EXPECT_NE(e.find(c.why), std::string::npos) << e;
  }
  const std::string e = errorOf("speeds", "name: x\nroute:\n  waypoints_enu_m: [[0, 0], [50, 0]]\n  speeds_kn: [5, 6, 7]\n");
  EXPECT_NE(e.find(":4:"), std::string::npos) << e;
  EXPECT_NE(e.find("route.speeds_kn"), std::string::npos) << e;
  EXPECT_NE(e.find("one per waypoint"), std::string::npos) << e;
  const std::string h = errorOf("hold", "name: x\nroute:\n  waypoints_enu_m: [[0, 0], [50, 0]]\n  start_hold_s: -1\n");
  EXPECT_NE(h.find(":4:"), std::string::npos) << h;
  EXPECT_NE(h.find("route.start_hold_s"), std::string::npos) << h;
}

TEST(Scenario, BuiltInRoutesHaveTideWeatherAndAThrottleChangeAndTheStillOneHasNone) {
  for (const char* name : {"halton_quay", "bohetherick", "calstock", "cotehele"}) {
    const Scenario s = loadScenario(builtinScenarioPath(name));
    const double tide = std::abs(TidalStream(s.current, s.route.waypoints_enu_m, 1).tideFactor(0.0)) * s.current.speed_mps;
    EXPECT_GE(tide, 0.4) << name;
    EXPECT_LE(tide, 1.5) << name;
    EXPECT_GE(s.wind.speed_mps, 4.0) << name;
    EXPECT_GT(s.wind.gust_std_mps, 0.0) << name;
    ASSERT_EQ(s.route.speeds_kn.size(), s.route.waypoints_enu_m.size()) << name;
    const auto [lo, hi] = std::minmax_element(s.route.speeds_kn.begin(), s.route.speeds_kn.end());
    EXPECT_GE(*hi / *lo, 1.2) << name;
    EXPECT_GT(s.route.start_hold_s, 0.0) << name;
    EXPECT_GE(s.outage.start_s, s.route.start_hold_s + 10.0) << name;  // under way, with fixes
  }
  const Scenario still = loadScenario(builtinScenarioPath("halton_quay_still"));
  EXPECT_EQ(still.current.speed_mps, 0.0);
  EXPECT_EQ(still.wind.speed_mps, 0.0);
  EXPECT_TRUE(still.route.speeds_kn.empty());
  EXPECT_EQ(still.route.start_hold_s, 0.0);
  EXPECT_EQ(still.imu.gyroscope_turn_on_bias_radps, imuGrade("mems").gyroscope_turn_on_bias_radps);
}

TEST(Simulator, IdenticalWorldForOneSeed) {
  auto run = [](std::uint64_t seed) {
    Scenario s = loadScenario(builtinScenarioPath("calstock"), {"duration_s=12", "seed=" + std::to_string(seed)});
    Simulator sim(s);
    std::vector<BoatState> out;
    while (auto ev = sim.next())
      if (auto* t = std::get_if<TruthEvent>(&*ev)) out.push_back(t->state);
    return out;
  };
  const auto a = run(5), b = run(5), c = run(6);
  ASSERT_EQ(a.size(), b.size());
  bool differs = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].T_world_body.translation(), b[i].T_world_body.translation());
    ASSERT_EQ(a[i].current_in_world_mps, b[i].current_in_world_mps);
    ASSERT_EQ(a[i].wind_in_world_mps, b[i].wind_in_world_mps);
    differs = differs || a[i].wind_in_world_mps != c[i].wind_in_world_mps;
  }
  EXPECT_TRUE(differs);
  EXPECT_TRUE(a.front().held);
  EXPECT_FALSE(a.back().held);
}

}  // namespace
}  // namespace tamar::sim
