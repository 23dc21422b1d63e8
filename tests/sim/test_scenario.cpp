// Scenario files: the four built-in routes load and are what they claim; unknown keys, bad
// values and malformed overrides are rejected with file, line, key and reason; geodesy round trip.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>

#include "tamar/sim/scenario.hpp"

namespace tamar::sim {
namespace {
using namespace tamar::wire;

std::filesystem::path writeTemp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("tamar_test_sim_" + name + ".yaml");
  std::ofstream(p) << text;
  return p;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, BuiltInRoutesLoadAndMatchThePapersRoutes) {
  const std::map<std::string, double> lengths{
      {"halton_quay", 340}, {"bohetherick", 285}, {"calstock", 400}, {"cotehele", 450}};
  for (const auto& [name, length] : lengths) {
    const Scenario s = loadScenario(builtinScenarioPath(name));
    EXPECT_EQ(s.name, name);
    EXPECT_NEAR(s.route.lengthM(), length, 0.05 * length) << name;
    EXPECT_GE(s.route.speed_kn, 5.0);
    EXPECT_LE(s.route.speed_kn, 7.0);
    // On the River Tamar between Calstock and Halton Quay.
    EXPECT_GT(s.origin.latitude_deg, 50.47);
    EXPECT_LT(s.origin.latitude_deg, 50.52);
    EXPECT_GT(s.origin.longitude_deg, -4.26);
    EXPECT_LT(s.origin.longitude_deg, -4.19);
    // The GPS outage covers most of the route once the boat is under way (the speeds, tide and
    // hold set the time; the world figures are in metrics.json `world`).
    ASSERT_TRUE(s.outage.enabled);
    const double under_way_s = s.duration_s - s.route.start_hold_s;
    const double covered = std::min(s.outage.end_s, s.duration_s) - s.outage.start_s;
    EXPECT_GT(covered, 0.75 * under_way_s) << name;
    EXPECT_TRUE(s.scene.IsMap());
  }
  EXPECT_EQ(builtinScenarioPath(kDefaultScenario).stem(), "halton_quay");
}

TEST(Scenario, UnknownKeyIsRejectedWithFileLineAndKey) {
  const auto p = writeTemp("unknown", "name: x\nroute:\n  waypoints_enu_m: [[0, 0], [50, 0]]\nimu:\n  rate_hzz: 200\n");
  const std::string e = errorOf([&] { loadScenario(p); });
  EXPECT_NE(e.find(p.string()), std::string::npos) << e;
  EXPECT_NE(e.find(":5:"), std::string::npos) << e;
  EXPECT_NE(e.find("imu.rate_hzz"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
}

TEST(Scenario, OutOfRangeValueIsRejectedWithKeyAndReason) {
  const auto p = writeTemp("range", "name: x\nroute:\n  waypoints_enu_m: [[0, 0], [50, 0]]\nwaves:\n  peak_period_s: 0.2\n");
  const std::string e = errorOf([&] { loadScenario(p); });
  EXPECT_NE(e.find("waves.peak_period_s"), std::string::npos) << e;
  EXPECT_NE(e.find(":5:"), std::string::npos) << e;
  EXPECT_NE(e.find("[1, 20]"), std::string::npos) << e;
  const std::string e2 = errorOf([&] { loadScenario(builtinScenarioPath("calstock"), {"imu.rate_hz=-5"}); });
  EXPECT_NE(e2.find("imu.rate_hz"), std::string::npos) << e2;
  const std::string e3 = errorOf([&] { loadScenario(builtinScenarioPath("calstock"), {"waves.spectrum=choppy"}); });
  EXPECT_NE(e3.find("waves.spectrum"), std::string::npos) << e3;
  const std::string e4 = errorOf([&] { loadScenario(builtinScenarioPath("calstock"), {"gps.latency_s=abc"}); });
  EXPECT_NE(e4.find("gps.latency_s"), std::string::npos) << e4;
  EXPECT_NE(e4.find("not a valid number"), std::string::npos) << e4;
}

TEST(Scenario, OverridesSetNestedKeysAndRejectUnknownOnes) {
  const Scenario s = loadScenario(builtinScenarioPath("cotehele"),
                                  {"waves.significant_height_m=0.5", "seed=7", "route.waypoints_enu_m=[[0,0],[30,0]]",
                                   "route.speeds_kn=[6, 5]",  // one per waypoint: checked against the new route
                                   "imu.mounting.position_in_body_m=[0.1, 0.2, 0.3]", "scene.anything=1"});
  EXPECT_EQ(s.waves.significant_height_m, 0.5);
  EXPECT_EQ(s.seed, 7U);
  ASSERT_EQ(s.route.waypoints_enu_m.size(), 2U);
  EXPECT_EQ(s.route.waypoints_enu_m[1].x(), 30.0);
  EXPECT_EQ(s.imu.mounting.position_in_body_m.y(), 0.2);
  EXPECT_EQ(s.scene["anything"].as<int>(), 1);  // raw: the renderer's loader checks it
  EXPECT_NE(errorOf([&] { loadScenario(builtinScenarioPath("cotehele"), {"boat.colour=red"}); }).find("boat.colour"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { loadScenario(builtinScenarioPath("cotehele"), {"no_equals_sign"}); }).find("dotted.key=value"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { loadScenario(builtinScenarioPath("cotehele"), {"seed.x=1"}); }).find("not a section"),
            std::string::npos);
}

TEST(Scenario, MissingFileAndBadYamlAreClearErrors) {
  EXPECT_NE(errorOf([] { loadScenario("/nonexistent/none.yaml"); }).find("/nonexistent/none.yaml"), std::string::npos);
  const auto p = writeTemp("bad", "name: [unclosed\n");
  EXPECT_NE(errorOf([&] { loadScenario(p); }).find("not valid YAML"), std::string::npos);
  EXPECT_NE(errorOf([] { builtinScenarioPath("atlantis"); }).find("halton_quay"), std::string::npos);
  const auto q = writeTemp("both", "name: x\nroute:\n  waypoints_enu_m: [[0, 0], [50, 0]]\n  waypoints_deg: [[50.5, -4.2], [50.51, -4.2]]\n");
  EXPECT_NE(errorOf([&] { loadScenario(q); }).find("exactly one"), std::string::npos);
}

TEST(Scenario, WaypointsInDegreesBecomeEnuThroughTheOrigin) {
  const auto p = writeTemp("deg",
                           "name: x\norigin: {latitude_deg: 50.5, longitude_deg: -4.2, height_m: 50}\n"
                           "route:\n  waypoints_deg: [[50.5, -4.2], [50.501, -4.2]]\n");
  const Scenario s = loadScenario(p);
  EXPECT_NEAR(s.route.waypoints_enu_m[0].norm(), 0.0, 1e-6);
  EXPECT_NEAR(s.route.waypoints_enu_m[1].y(), 111.2, 0.3);  // 0.001 deg of latitude
  EXPECT_NEAR(s.route.waypoints_enu_m[1].x(), 0.0, 1e-6);
}

TEST(Scenario, RangesBoundTheWorld) {
  // Hostile routes and rates: a far waypoint (it used to crash the estuary generator), a route
  // too long to build, a waypoint that is not finite, and a run that asks for more messages
  // than a machine holds. Each is an error naming the key, never a hang.
  const auto base = writeTemp("bounds", "name: x\nroute:\n  waypoints_enu_m: [[0, 0], [50, 0]]\n");
  auto err = [&](const std::vector<std::string>& o) { return errorOf([&] { loadScenario(base, o); }); };
  for (const char* far : {"route.waypoints_enu_m=[[0,0],[1e15,0]]", "route.waypoints_enu_m=[[0,0],[0,-60000]]",
                          "route.waypoints_enu_m=[[0,0],[.inf,0]]", "route.waypoints_enu_m=[[0,0],[.nan,0]]"}) {
    const std::string e = err({far, "duration_s=2"});
    EXPECT_NE(e.find("route.waypoints_enu_m"), std::string::npos) << far << ": " << e;
    EXPECT_NE(e.find("50 km"), std::string::npos) << far << ": " << e;
  }
  const auto null_island = writeTemp("null_island", "name: x\nroute:\n  waypoints_deg: [[50.4975, -4.2096], [0, 0]]\n");
  EXPECT_NE(errorOf([&] { loadScenario(null_island); }).find("50 km"), std::string::npos);
  // 4 legs of 40 km each: every waypoint near the origin, but 160 km of channel.
  const std::string e = err({"route.waypoints_enu_m=[[0,0],[40000,0],[0,0],[40000,0],[0,0]]"});
  EXPECT_NE(e.find("at most 100 km"), std::string::npos) << e;
  const std::string b = err({"duration_s=86400", "imu.rate_hz=1000"});
  EXPECT_NE(b.find("key 'duration_s'"), std::string::npos) << b;
  EXPECT_NE(b.find("imu.rate_hz x duration_s is 86400000 messages"), std::string::npos) << b;
  EXPECT_EQ(err({"duration_s=86400"}), "");  // a day at the default rates is fine
}

TEST(Geodesy, EnuAndWgs84RoundTrip) {
  const LocalTangentPlane plane({50.4870, -4.2330, 55.0});
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(318.1, -89.5, 1.2),
                                  Eigen::Vector3d(-2000, 1500, -3)}) {
    const GeodeticPoint g = plane.toWgs84(p);
    EXPECT_LT((plane.toEnu(g) - p).norm(), 1e-6);
  }
  const GeodeticPoint east = plane.toWgs84(Eigen::Vector3d(100, 0, 0));
  EXPECT_GT(east.longitude_deg, -4.2330);
  EXPECT_NEAR(east.latitude_deg, 50.4870, 1e-5);
  EXPECT_THROW(LocalTangentPlane({95.0, 0, 0}), std::invalid_argument);
}

TEST(Scenario, UnknownKeySuggestsTheNearest) {
  try {
    loadScenario(builtinScenarioPath("halton_quay"), {"waves.spectrom=jonswap"});
    FAIL() << "an unknown key must be refused";
  } catch (const std::exception& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("did you mean 'waves.spectrum'"), std::string::npos) << m;
    EXPECT_NE(m.find("known: "), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace tamar::sim
