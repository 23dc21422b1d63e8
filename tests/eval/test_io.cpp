// Trajectory readers and writers: round trips, format detection, GPS to ENU, and bad files that
// must fail with "<file>:<line>: <reason>".
#include <gtest/gtest.h>

#include <GeographicLib/Geodesic.hpp>

#include <filesystem>
#include <fstream>
#include <random>

#include "tamar/eval/io.hpp"

namespace tamar::eval {
namespace {

namespace fs = std::filesystem;

class EvalIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tamar_eval_io_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& text) {
    const auto p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  /// Expects `fn` to throw TrajectoryFileError at `line` with `fragment` in the message.
  template <typename Fn>
  void expectFileError(Fn fn, const fs::path& file, std::size_t line, const std::string& fragment) {
    try {
      fn();
      ADD_FAILURE() << "no error for " << file;
    } catch (const TrajectoryFileError& e) {
      EXPECT_EQ(e.line(), line) << e.what();
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(file.string() + ":" + std::to_string(line) + ": ", 0), 0u) << what;
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
    }
  }
  fs::path dir_;
};

Trajectory randomTrajectory(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd(0.0, 10.0);
  Trajectory t;
  for (std::size_t k = 0; k < n; ++k) {
    StampedPose p;
    p.t_ns = 1'403'715'529'112'143'517 + static_cast<TimeNs>(k) * 33'333'333;
    p.p_body_in_world_m = {nd(rng), nd(rng), nd(rng)};
    p.q_world_body = Eigen::Quaterniond(nd(rng), nd(rng), nd(rng), nd(rng)).normalized();
    t.poses.push_back(p);
  }
  return t;
}

TEST_F(EvalIo, TumAndEurocRoundTripBitForBit) {
  const auto t = randomTrajectory(50, 3);
  writeTum(t, dir_ / "a.tum");
  writeEurocGroundTruth(t, dir_ / "a.csv");
  for (const auto& back : {readTum(dir_ / "a.tum"), readEurocGroundTruth(dir_ / "a.csv")}) {
    ASSERT_EQ(back.poses.size(), t.poses.size());
    for (std::size_t k = 0; k < t.poses.size(); ++k) {
      EXPECT_EQ(back.poses[k].t_ns, t.poses[k].t_ns);
      EXPECT_EQ(back.poses[k].p_body_in_world_m, t.poses[k].p_body_in_world_m);
      EXPECT_LT(back.poses[k].q_world_body.angularDistance(t.poses[k].q_world_body), 1e-12);
    }
  }
  EXPECT_EQ(detectTrajectoryFormat(dir_ / "a.tum"), TrajectoryFormat::kTum);
  EXPECT_EQ(detectTrajectoryFormat(dir_ / "a.csv"), TrajectoryFormat::kEuroc);
}

TEST_F(EvalIo, KittiRoundTripWithTimes) {
  const auto t = randomTrajectory(20, 4);
  writeKitti(t, dir_ / "k.txt", dir_ / "k_times.txt");
  const auto back = readKitti(dir_ / "k.txt", dir_ / "k_times.txt");
  ASSERT_EQ(back.poses.size(), 20u);
  EXPECT_TRUE(back.has_timestamps);
  for (std::size_t k = 0; k < t.poses.size(); ++k) {
    EXPECT_EQ(back.poses[k].t_ns, t.poses[k].t_ns);
    EXPECT_LT((back.poses[k].p_body_in_world_m - t.poses[k].p_body_in_world_m).norm(), 1e-12);
    EXPECT_LT(back.poses[k].q_world_body.angularDistance(t.poses[k].q_world_body), 1e-9);
  }
  EXPECT_FALSE(readKitti(dir_ / "k.txt").has_timestamps);
  EXPECT_EQ(detectTrajectoryFormat(dir_ / "k.txt"), TrajectoryFormat::kKitti);
}

TEST_F(EvalIo, GpsFixesToLocalEnu) {
  // Two fixes 100 m apart due north and 50 m due east of the origin (GeographicLib geodesics).
  const GeographicLib::Geodesic& g = GeographicLib::Geodesic::WGS84();
  const double lat0 = 50.45, lon0 = -4.22;  // the Tamar at Halton Quay
  double lat1, lon1, lat2, lon2;
  g.Direct(lat0, lon0, 0.0, 100.0, lat1, lon1);
  g.Direct(lat0, lon0, 90.0, 50.0, lat2, lon2);
  std::vector<GpsFix> fixes(4);
  for (std::size_t k = 0; k < fixes.size(); ++k) {
    fixes[k].t_ns = static_cast<TimeNs>(k) * kNsPerSecond;
    fixes[k].fix_valid = true;
    fixes[k].quality = GpsQuality::kGps;
  }
  fixes[0].latitude_deg = lat0, fixes[0].longitude_deg = lon0;
  fixes[1].latitude_deg = lat1, fixes[1].longitude_deg = lon1;
  fixes[2].fix_valid = false;  // a dropout: skipped and counted
  fixes[2].quality = GpsQuality::kNoFix;
  fixes[3].latitude_deg = lat2, fixes[3].longitude_deg = lon2, fixes[3].altitude_m = 2.0;
  writeGpsFixes(fixes, dir_ / "gps.csv");
  const auto read = readGpsFixes(dir_ / "gps.csv");
  EXPECT_EQ(read.size(), 3u);
  EXPECT_EQ(detectTrajectoryFormat(dir_ / "gps.csv"), TrajectoryFormat::kGps);
  GpsConversionReport rep;
  const auto t = gpsFixesToEnu(fixes, std::nullopt, "gps", &rep);
  EXPECT_EQ(rep.used, 3u);
  EXPECT_EQ(rep.skipped_invalid, 1u);
  EXPECT_FALSE(t.has_orientation);
  EXPECT_LT(t.poses[0].p_body_in_world_m.norm(), 1e-9);
  EXPECT_NEAR(t.poses[1].p_body_in_world_m.y(), 100.0, 0.01);
  EXPECT_NEAR(t.poses[1].p_body_in_world_m.x(), 0.0, 0.01);
  EXPECT_NEAR(t.poses[2].p_body_in_world_m.x(), 50.0, 0.01);
  EXPECT_NEAR(t.poses[2].p_body_in_world_m.z(), 2.0, 0.01);
  const auto from_file = readTrajectory(dir_ / "gps.csv", TrajectoryFormat::kGps, std::nullopt,
                                        GeodeticOrigin{lat0, lon0, 0.0});
  EXPECT_NEAR(from_file.poses[1].p_body_in_world_m.y(), 100.0, 0.01);
}

TEST_F(EvalIo, RepeatedTimestampsAreKeptAndCounted) {
  const auto p = write("rep.tum", "1 0 0 0 0 0 0 1\n2 1 0 0 0 0 0 1\n2 1.1 0 0 0 0 0 1\n3 2 0 0 0 0 0 1\n");
  const auto t = readTum(p);
  EXPECT_EQ(t.poses.size(), 4u);
  EXPECT_EQ(t.repeated_timestamps, 1u);
}

TEST_F(EvalIo, BadFilesNameFileAndLine) {
  const auto good = "# comment\n1.0 0 0 0 0 0 0 1\n";
  {
    const auto p = write("cols.tum", std::string(good) + "2.0 1 2 3 0 0 1\n");
    expectFileError([&] { readTum(p); }, p, 3, "expected 8 fields");
  }
  {
    const auto p = write("nan.tum", std::string(good) + "\n2.0 1 nan 3 0 0 0 1\n");
    expectFileError([&] { readTum(p); }, p, 4, "not finite");
  }
  {
    const auto p = write("word.tum", std::string(good) + "2.0 1 two 3 0 0 0 1\n");
    expectFileError([&] { readTum(p); }, p, 3, "'two' is not a number");
  }
  {
    const auto p = write("quat.tum", std::string(good) + "2.0 1 2 3 0 0 0 2\n");
    expectFileError([&] { readTum(p); }, p, 3, "quaternion norm");
  }
  {
    const auto p = write("back.tum", std::string(good) + "0.5 1 2 3 0 0 0 1\n");
    expectFileError([&] { readTum(p); }, p, 3, "goes back in time");
  }
  {
    const auto p = write("empty.tum", "# nothing\n\n");
    expectFileError([&] { readTum(p); }, p, 0, "no poses");
  }
  {
    const auto p = dir_ / "missing.tum";
    expectFileError([&] { readTum(p); }, p, 0, "cannot open");
  }
  {
    const auto p = write("rot.kitti", "1 0 0 0 0 1 0 0 0 0 1 0\n2 0 0 0 0 1 0 0 0 0 1 0\n");
    expectFileError([&] { readKitti(p); }, p, 2, "not orthonormal");
  }
  {
    const auto poses = write("k.kitti", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 1 0 1 0 0 0 0 1 0\n");
    const auto times = write("k_times.txt", "0.0\n");
    expectFileError([&] { readKitti(poses, times); }, times, 1, "has 1 times but");
  }
  {
    const auto p = write("bad.csv", "#timestamp,x\n100,1,2,3,1,0,0,0\n200,1,2,3,1,0,0\n");
    expectFileError([&] { readEurocGroundTruth(p); }, p, 3, "at least 8");
  }
  {
    const auto p = write("ns.csv", "100,1,2,3,1,0,0,0\n2.5e2,1,2,3,1,0,0,0\n");
    expectFileError([&] { readEurocGroundTruth(p); }, p, 2, "not an integer");
  }
  {
    const auto p = write("gps.csv", "# t_ns,latitude_deg,longitude_deg,altitude_m\n0,50.4,-4.2,0\n1,95.0,-4.2,0\n");
    expectFileError([&] { readGpsFixes(p); }, p, 3, "latitude_deg");
  }
  {
    const auto p = write("what.txt", "1 2 3\n");
    expectFileError([&] { detectTrajectoryFormat(p); }, p, 1, "cannot detect");
  }
  EXPECT_THROW(trajectoryFormatFromString("csv"), std::invalid_argument);
}

TEST_F(EvalIo, NonFiniteAndFarOffValuesAreRejectedInEveryReader) {
  // Hostile values the readers must refuse by name and line: NaN/inf in any column, and
  // positions so far off (1e300 m) that squared distances overflow downstream.
  const auto good_tum = "1.0 0 0 0 0 0 0 1\n";
  for (const auto& [bad, fragment] : std::vector<std::pair<std::string, std::string>>{
           {"2.0 inf 0 0 0 0 0 1", "not finite"}, {"2.0 0 0 -inf 0 0 0 1", "not finite"},
           {"2.0 1e300 0 0 0 0 0 1", "out of range"}, {"2.0 0 0 0 nan 0 0 1", "not finite"},
           {"nan 0 0 0 0 0 0 1", "not finite"}, {"1e300 0 0 0 0 0 0 1", "out of range"}}) {
    const auto p = write("h.tum", std::string(good_tum) + bad + "\n");
    expectFileError([&] { readTum(p); }, p, 2, fragment);
  }
  const auto id = "1 0 0 0 0 1 0 0 0 0 1 0\n";
  for (const auto& [bad, fragment] : std::vector<std::pair<std::string, std::string>>{
           {"1 0 0 nan 0 1 0 0 0 0 1 0", "not finite"}, {"1 0 0 2e9 0 1 0 0 0 0 1 0", "out of range"},
           {"nan 0 0 0 0 1 0 0 0 0 1 0", "not finite"}}) {
    const auto p = write("h.kitti", std::string(id) + bad + "\n");
    expectFileError([&] { readKitti(p); }, p, 2, fragment);
  }
  {
    const auto poses = write("t.kitti", std::string(id) + id);
    const auto times = write("t_times.txt", "0.0\nnan\n");
    expectFileError([&] { readKitti(poses, times); }, times, 2, "not finite");
  }
  for (const auto& [bad, fragment] : std::vector<std::pair<std::string, std::string>>{
           {"200,nan,2,3,1,0,0,0", "not finite"}, {"200,1,2,1e300,1,0,0,0", "out of range"},
           {"200,1,2,3,1,0,0,0,inf", "not finite"}, {"-9223372036854775809,1,2,3,1,0,0,0", "not an integer"}}) {
    const auto p = write("h.csv", "100,1,2,3,1,0,0,0\n" + bad + "\n");
    expectFileError([&] { readEurocGroundTruth(p); }, p, 2, fragment);
  }
}

}  // namespace
}  // namespace tamar::eval
