// `mpirun -np 2 tamar montecarlo ... --runs 4` gives the same runs.csv as one process.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <nlohmann/json.hpp>

#include "tamar/test/data.hpp"
#include "tamar/test/process.hpp"

namespace {

namespace fs = std::filesystem;

const char* kStudy =
    "montecarlo halton_quay --runs 4 --seed-base 11 --set duration_s=4.5 --set outage.start_s=2.5 --set route.start_hold_s=0 "
    "--vary waves.significant_height_m=0.05:0.3 --estimators paper,opengv2pt";

TEST(MonteCarloStudy, TwoRanksGiveTheSameRunsCsvAsOneProcess) {
  if (std::system("command -v mpirun >/dev/null 2>&1") != 0) GTEST_SKIP() << "mpirun not installed";
  const auto one = fs::temp_directory_path() / ("tamar_mc1_" + std::to_string(getpid()));
  const auto two = fs::temp_directory_path() / ("tamar_mc2_" + std::to_string(getpid()));
  fs::remove_all(one);
  fs::remove_all(two);
  const auto r1 = tamar::test::runTamar(std::string(kStudy) + " --out " + one.string());
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  const std::string mpirun = "env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe -np 2 " +
                             (tamar::test::binDir() / "tamar").string() + " " + kStudy + " --out " + two.string() +
                             " 2>&1";
  ASSERT_EQ(std::system(mpirun.c_str()), 0);
  const auto csv1 = tamar::test::readFile((one / "runs.csv").string());
  const auto csv2 = tamar::test::readFile((two / "runs.csv").string());
  ASSERT_FALSE(csv1.empty());
  EXPECT_EQ(csv1, csv2);
  // 4 runs x 2 estimators + header.
  EXPECT_EQ(std::count(csv1.begin(), csv1.end(), '\n'), 9);
  // The drawn sea state is a column, within its range, the same for both estimators of a run.
  std::istringstream in(csv1);
  std::string header, line;
  std::getline(in, header);
  std::vector<std::string> names;
  for (std::stringstream h(header); std::getline(h, line, ',');) names.push_back(line);
  const auto col = std::find(names.begin(), names.end(), "vary.waves.significant_height_m") - names.begin();
  ASSERT_LT(static_cast<std::size_t>(col), names.size()) << header;
  std::map<std::string, std::set<double>> per_run;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    for (std::stringstream l(line); std::getline(l, header, ',');) f.push_back(header);
    ASSERT_EQ(f.size(), names.size()) << line;
    const double hs = std::stod(f[static_cast<std::size_t>(col)]);
    EXPECT_GE(hs, 0.05);
    EXPECT_LE(hs, 0.3);
    per_run[f[0]].insert(hs);
  }
  EXPECT_EQ(per_run.size(), 4U);
  for (const auto& [run, values] : per_run) EXPECT_EQ(values.size(), 1U) << "run " << run;
  const auto s = nlohmann::json::parse(tamar::test::readFile((two / "summary.json").string()));
  EXPECT_EQ(s["ranks"].get<int>(), 2);
  EXPECT_EQ(s["runs"].get<int>(), 4);
  EXPECT_TRUE(s["estimators"].contains("paper"));
  fs::remove_all(one);
  fs::remove_all(two);
}

// --frame-cache: runs.csv is the same without the cache, rendering into it and reading from it;
// a study that changes only an estimator option reads every frame from it.
TEST(MonteCarloStudy, FrameCacheGivesTheSameRunsCsv) {
  const std::string study =
      "montecarlo halton_quay --runs 2 --seed-base 5 --set duration_s=3 --set outage.start_s=1.5 "
      "--set route.start_hold_s=0 --estimators paper,deadreckoning";
  const auto base = fs::temp_directory_path() / ("tamar_mcfc_" + std::to_string(getpid()));
  fs::remove_all(base);
  const auto cache = base / "cache";
  const auto plain = tamar::test::runTamar(study + " --out " + (base / "plain").string());
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const auto fill = tamar::test::runTamar(study + " --frame-cache " + cache.string() + " --out " + (base / "fill").string());
  ASSERT_EQ(fill.exit_code, 0) << fill.output;
  const auto reuse = tamar::test::runTamar(study + " --frame-cache " + cache.string() + " --out " + (base / "reuse").string());
  ASSERT_EQ(reuse.exit_code, 0) << reuse.output;
  const auto csv = tamar::test::readFile((base / "plain/runs.csv").string());
  ASSERT_FALSE(csv.empty());
  EXPECT_EQ(csv, tamar::test::readFile((base / "fill/runs.csv").string()));
  EXPECT_EQ(csv, tamar::test::readFile((base / "reuse/runs.csv").string()));
  const auto s1 = nlohmann::json::parse(tamar::test::readFile((base / "fill/summary.json").string()));
  const auto s2 = nlohmann::json::parse(tamar::test::readFile((base / "reuse/summary.json").string()));
  EXPECT_FALSE(nlohmann::json::parse(tamar::test::readFile((base / "plain/summary.json").string())).contains("frame_cache"));
  EXPECT_EQ(s1["frame_cache"]["hits"].get<std::uint64_t>(), 0u);
  const auto frames = s1["frame_cache"]["writes"].get<std::uint64_t>();
  EXPECT_GE(frames, 2u * 55u);  // 2 runs of 3 s at 20 Hz
  EXPECT_EQ(s2["frame_cache"]["hits"].get<std::uint64_t>(), frames);
  EXPECT_EQ(s2["frame_cache"]["writes"].get<std::uint64_t>(), 0u);
  EXPECT_GT(s2["frame_cache"]["size_bytes"].get<std::uint64_t>(), frames * 800u * 600u);
  const auto other = tamar::test::runTamar(study + " --set estimator.paper.tracker.max_features=250 --frame-cache " +
                                           cache.string() + " --out " + (base / "other").string());
  ASSERT_EQ(other.exit_code, 0) << other.output;
  const auto s3 = nlohmann::json::parse(tamar::test::readFile((base / "other/summary.json").string()));
  EXPECT_EQ(s3["frame_cache"]["hits"].get<std::uint64_t>(), frames);
  EXPECT_EQ(s3["frame_cache"]["misses"].get<std::uint64_t>(), 0u);
  fs::remove_all(base);
}

// A study that stopped part-way goes on with --resume: the runs its checkpoints hold are taken
// (not computed again: their timing rows are the first pass's), the others computed, and
// runs.csv is the uninterrupted study's. A checkpoint that is corrupt, or of another run, is
// computed again; one of another study stops the study before any run, naming what differs.
TEST(MonteCarloStudy, ResumeTakesTheCheckpointedRunsAndGivesTheSameRunsCsv) {
  const std::string study =
      "montecarlo halton_quay --seed-base 9 --set duration_s=3 --set outage.start_s=1.5 "
      "--set route.start_hold_s=0 --estimators paper,deadreckoning";
  const auto base = fs::temp_directory_path() / ("tamar_mcresume_" + std::to_string(getpid()));
  fs::remove_all(base);
  const auto out = base / "study";
  const auto first = tamar::test::runTamar(study + " --runs 3 --out " + out.string());
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const auto csv = tamar::test::readFile((out / "runs.csv").string());
  const auto timing = tamar::test::readFile((out / "timing.csv").string());
  ASSERT_FALSE(csv.empty());
  for (const char* f : {"run_00000.json", "run_00001.json", "run_00002.json"})
    ASSERT_TRUE(fs::exists(out / "checkpoints" / f)) << f;
  auto timingRow = [](const std::string& table, int run) {
    std::istringstream in(table);
    std::string line;
    while (std::getline(in, line))
      if (line.rfind(std::to_string(run) + ",", 0) == 0) return line;
    return std::string();
  };
  auto summary = [&] { return nlohmann::json::parse(tamar::test::readFile((out / "summary.json").string())); };

  // The study stopped after run 0: runs 1 and 2 have no checkpoint.
  fs::remove(out / "checkpoints" / "run_00001.json");
  fs::remove(out / "checkpoints" / "run_00002.json");
  fs::remove(out / "runs.csv");
  const auto resumed = tamar::test::runTamar(study + " --runs 3 --resume --out " + out.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(tamar::test::readFile((out / "runs.csv").string()), csv);
  EXPECT_EQ(timingRow(tamar::test::readFile((out / "timing.csv").string()), 0), timingRow(timing, 0));
  EXPECT_EQ(summary()["checkpoints"]["runs_resumed"].get<int>(), 1);
  EXPECT_EQ(summary()["checkpoints"]["corrupt_recomputed"].get<int>(), 0);

  // A truncated checkpoint, and one that holds another run: both computed again.
  const auto c0 = out / "checkpoints" / "run_00000.json";
  const auto text0 = tamar::test::readFile(c0.string());
  { std::ofstream(c0, std::ios::trunc) << text0.substr(0, text0.size() / 2); }
  fs::copy_file(out / "checkpoints" / "run_00002.json", out / "checkpoints" / "run_00001.json",
                fs::copy_options::overwrite_existing);
  const auto repaired = tamar::test::runTamar(study + " --runs 3 --resume --out " + out.string());
  ASSERT_EQ(repaired.exit_code, 0) << repaired.output;
  EXPECT_EQ(tamar::test::readFile((out / "runs.csv").string()), csv);
  EXPECT_NE(repaired.output.find("corrupt"), std::string::npos) << repaired.output;
  EXPECT_EQ(summary()["checkpoints"]["runs_resumed"].get<int>(), 1);
  EXPECT_EQ(summary()["checkpoints"]["corrupt_recomputed"].get<int>(), 2);

  // Extended by a run: the three saved ones are taken.
  const auto extended = tamar::test::runTamar(study + " --runs 4 --resume --out " + out.string());
  ASSERT_EQ(extended.exit_code, 0) << extended.output;
  const auto csv4 = tamar::test::readFile((out / "runs.csv").string());
  EXPECT_EQ(csv4.substr(0, csv.size()), csv);
  EXPECT_EQ(summary()["checkpoints"]["runs_resumed"].get<int>(), 3);

  // Another study's checkpoints are refused before any run, naming what differs.
  const auto other = tamar::test::runTamar(study + " --runs 4 --set estimator.paper.tracker.max_features=250 --resume --out " +
                                           out.string());
  EXPECT_NE(other.exit_code, 0);
  EXPECT_NE(other.output.find("another study"), std::string::npos) << other.output;
  EXPECT_NE(other.output.find("it differs in: set)"), std::string::npos) << other.output;
  EXPECT_EQ(tamar::test::readFile((out / "runs.csv").string()), csv4);  // untouched
  fs::remove_all(base);
}

}  // namespace
