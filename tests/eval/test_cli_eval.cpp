// `tamar eval` run as a process, as a user would: one JSON object on stdout, clear errors.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "tamar/eval/plots.hpp"
#include "tamar/test/data.hpp"

namespace {

namespace fs = std::filesystem;

struct RunResult {
  int exit_code;
  std::string out;
};

RunResult runTamar(const std::string& args, bool merge_stderr) {
  const std::string cmd = "env -u DISPLAY -u WAYLAND_DISPLAY " + (tamar::test::binDir() / "tamar").string() + " " + args +
                          (merge_stderr ? " 2>&1" : " 2>/dev/null");
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return {-1, "popen failed"};
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) out += buf.data();
  const int rc = pclose(p);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, out};
}

void expectStats(const nlohmann::json& j, const char* method) {
  ASSERT_TRUE(j.contains(method)) << j.dump(2);
  for (const char* key : {"n", "rmse_m", "mean_m", "median_m", "max_m"})
    EXPECT_TRUE(j[method].contains(key)) << method << " lacks " << key << ": " << j[method].dump();
}

TEST(EvalCli, KittiSim3AteMatchesEvo) {
  TAMAR_REQUIRE_DATA(gt, "trajectories/KITTI_00_gt.txt");
  TAMAR_REQUIRE_DATA(est, "trajectories/KITTI_00_ORB.txt");
  const auto r = runTamar("eval --reference " + gt.string() + " --estimate " + est.string() + " --method ate --align sim3", false);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  expectStats(j, "ate");
  EXPECT_EQ(j["ate"]["n"].get<int>(), 4541);
  EXPECT_NEAR(j["ate"]["rmse_m"].get<double>(), 0.94, 0.01 * 0.94);
  EXPECT_EQ(j["reference"]["format"], "kitti");
  EXPECT_TRUE(j["association"]["by_index"].get<bool>());
  EXPECT_FALSE(j.contains("paper_metric"));
}

TEST(EvalCli, AllMethodsOnEuroc) {
  TAMAR_REQUIRE_DATA(gt, "trajectories/V102_groundtruth.csv");
  TAMAR_REQUIRE_DATA(est, "trajectories/V102.txt");
  const auto r = runTamar("eval --reference " + gt.string() + " --estimate " + est.string() + " --method all", false);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* m : {"paper_metric", "ate", "rpe", "truth"}) expectStats(j, m);
  EXPECT_NEAR(j["ate"]["rmse_m"].get<double>(), 0.092, 0.01 * 0.092);
  EXPECT_EQ(j["estimate"]["format"], "tum");
  EXPECT_EQ(j["reference"]["format"], "euroc");
  EXPECT_GT(j["rpe"]["lengths"].size(), 0u);
  // A window narrows every method to it.
  const double b = j["estimate"]["begin_s"].get<double>();
  const auto w = runTamar("eval --reference " + gt.string() + " --estimate " + est.string() + " --method truth --window " +
                              std::to_string(b + 10.0) + ":" + std::to_string(b + 20.0),
                          false);
  ASSERT_EQ(w.exit_code, 0) << w.out;
  const auto jw = nlohmann::json::parse(w.out);
  EXPECT_NEAR(jw["truth"]["n"].get<double>(), 100.0, 2.0);  // 10 s at 10 Hz
}

TEST(EvalCli, PlotsAreWritten) {
  TAMAR_REQUIRE_DATA(gt, "trajectories/V102_groundtruth.csv");
  TAMAR_REQUIRE_DATA(est, "trajectories/V102.txt");
  const auto cap = tamar::eval::probePlotting();
  if (!cap.available) GTEST_SKIP() << "plotting unavailable: " << cap.detail;
  const auto dir = fs::temp_directory_path() / ("tamar_eval_cli_plots_" + std::to_string(::getpid()));
  const auto r = runTamar("eval --reference " + gt.string() + " --estimate " + est.string() + " --method paper --plots " +
                              dir.string(),
                          false);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["plots"].size(), 3u);
  for (const auto& p : j["plots"]) EXPECT_GT(fs::file_size(p.get<std::string>()), 2000u) << p;
  fs::remove_all(dir);
}

TEST(EvalCli, BadFileFailsNamingFileAndLine) {
  const auto dir = fs::temp_directory_path() / ("tamar_eval_cli_bad_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "ok.tum") << "1 0 0 0 0 0 0 1\n2 1 0 0 0 0 0 1\n3 2 0 0 0 0 0 1\n";
  std::ofstream(dir / "bad.tum") << "1 0 0 0 0 0 0 1\n2 1 0 zero 0 0 0 1\n";
  const auto r = runTamar("eval --reference " + (dir / "ok.tum").string() + " --estimate " + (dir / "bad.tum").string(), true);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.out.find((dir / "bad.tum").string() + ":2:"), std::string::npos) << r.out;
  const auto f = runTamar("eval --reference " + (dir / "ok.tum").string() + " --estimate " + (dir / "ok.tum").string() +
                              " --format xyz",
                          true);
  EXPECT_NE(f.exit_code, 0);
  fs::remove_all(dir);
}

}  // namespace
