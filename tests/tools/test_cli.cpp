// Runs the built `tamar` executable as a user would.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <unistd.h>

#include "tamar/test/process.hpp"

namespace {

using tamar::test::runTamar;
using tamar::test::runTamarSplit;

TEST(Cli, VersionPrintsProjectVersion) {
  const auto r = runTamar("--version");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.rfind("tamar ", 0), 0u) << r.output;
}

TEST(Cli, InfoReportsOffscreenGlWithoutDisplay) {
  const auto r = runTamar("info --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  ASSERT_TRUE(j.contains("capabilities")) << r.output;
  for (const char* cap : {"offscreen_gl", "mpi", "aravis", "gpsd_client"}) {
    ASSERT_TRUE(j["capabilities"].contains(cap)) << cap;
    EXPECT_FALSE(j["capabilities"][cap]["detail"].get<std::string>().empty()) << cap;
  }
  // This machine (and CI) has Mesa's OSMesa: the live render must succeed with no DISPLAY.
  EXPECT_TRUE(j["capabilities"]["offscreen_gl"]["available"].get<bool>()) << r.output;
  EXPECT_TRUE(j["capabilities"]["mpi"]["available"].get<bool>()) << r.output;
}

TEST(Cli, UnknownSubcommandFailsWithMessage) {
  const auto r = runTamar("frobnicate");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(r.output.empty());
}

// `tamar render --poses FILE`: the frame at a run's own pose (a TUM camera trajectory, e.g. its
// truth.tum), not the route's kinematics; a file with no pose near the time is refused.
TEST(Cli, RenderAtThePoseOfATumFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("tamar_cli_poses_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto tum = dir / "poses.tum";
  {
    std::ofstream f(tum);
    // Two camera poses 50 ms apart, 30 m east of the origin, looking north (x east, y down, z north).
    f << "# t_s x_m y_m z_m qx qy qz qw\n";
    f << "5.0025 30 1 0.7 -0.70710678 0 0 0.70710678\n";
    f << "5.0525 30.15 1 0.7 -0.70710678 0 0 0.70710678\n";
  }
  const auto out = dir / "frame";
  const auto r = runTamarSplit("render halton_quay --time 5.0 --poses " + tum.string() + " --out " + out.string(), 120);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto stats = nlohmann::json::parse(tamar::test::readFile((out / "stats.json").string()));
  EXPECT_NEAR(stats["time_s"].get<double>(), 5.0025, 1e-9);
  EXPECT_NEAR(stats["T_world_cam"]["p_m"][0].get<double>(), 30.0, 1e-9);
  EXPECT_NEAR(stats["T_world_cam"]["p_m"][1].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(stats["T_world_cam"]["q_xyzw"][0].get<double>(), -0.70710678, 1e-6);
  EXPECT_EQ(stats["pose_source"].get<std::string>(), tum.string());
  // Each frame's motion over the exposure comes from the file: the last sample takes it from the
  // one before (as `tamar run` takes it from the frame before), so it is blurred as the first is.
  EXPECT_GT(stats["sensor"]["motion_blur_max_px"].get<double>(), 0.0);
  const auto last = runTamarSplit("render halton_quay --time 5.05 --poses " + tum.string() + " --out " + out.string(), 120);
  ASSERT_EQ(last.exit_code, 0) << last.err;
  const auto last_stats = nlohmann::json::parse(tamar::test::readFile((out / "stats.json").string()));
  EXPECT_NEAR(last_stats["time_s"].get<double>(), 5.0525, 1e-9);
  // The same motion, seen 0.15 m on (the nearest depth differs a little): not the unblurred frame
  // that an exposure motion of zero would give.
  EXPECT_GT(last_stats["sensor"]["motion_blur_max_px"].get<double>(), 0.5 * stats["sensor"]["motion_blur_max_px"].get<double>());
  const auto far = runTamarSplit("render halton_quay --time 9 --poses " + tum.string() + " --out " + out.string(), 60);
  EXPECT_NE(far.exit_code, 0);
  EXPECT_NE(far.err.find("no pose within 0.05 s"), std::string::npos) << far.err;
  std::filesystem::remove_all(dir);
}

// Seeds take the whole 64-bit range (montecarlo's run seeds do), exactly; anything else is an
// error, never another seed: CLI11's own conversion clamped 11492210018108075151 to 2^63 - 1.
TEST(Cli, SeedsAreExactOrRefused) {
  const auto dir = std::filesystem::temp_directory_path() / ("tamar_cli_seed_" + std::to_string(::getpid()));
  const auto r = runTamarSplit("render halton_quay --time 0 --seed 11492210018108075151 --out " + dir.string(), 120);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto stats = nlohmann::json::parse(tamar::test::readFile((dir / "stats.json").string()));
  EXPECT_EQ(stats["seed"].get<std::uint64_t>(), 11492210018108075151ULL);
  std::filesystem::remove_all(dir);
  for (const std::string bad : {"18446744073709551616", "-1", "010", "0x10", "12abc"}) {
    const auto e = runTamarSplit("run halton_quay --seed " + bad + " --out " + dir.string(), 30);
    EXPECT_NE(e.exit_code, 0) << bad;
    EXPECT_NE(e.err.find("seed"), std::string::npos) << bad << ": " << e.err;
    EXPECT_FALSE(std::filesystem::exists(dir)) << bad;
  }
  const auto mc = runTamarSplit("montecarlo halton_quay --runs 1 --seed-base -1 --out " + dir.string(), 30);
  EXPECT_NE(mc.exit_code, 0);
  EXPECT_NE(mc.err.find("seed"), std::string::npos) << mc.err;
}

}  // namespace
