// The hostile-input corpus (tests/hostile/, README there): one input per class of bad input,
// each through the `tamar` command a user would run. Every case ends in a clear error on stderr
// with a non-zero exit and nothing on stdout, or in a counted recovery: never a signal, a hang
// (the time limit) or a silent wrong answer.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tamar/test/data.hpp"
#include "tamar/test/process.hpp"

namespace {

using tamar::test::runTamarSplit;
using tamar::test::SplitResult;
namespace fs = std::filesystem;

std::string hostile(const std::string& name) { return (tamar::test::sourceDir() / "tests/hostile" / name).string(); }

/// A clear error: non-zero exit, no signal, the message on stderr (containing `fragment`), and
/// nothing on stdout that a pipe into a data file would swallow.
void expectClearError(const SplitResult& r, const std::string& fragment, const std::string& what) {
  EXPECT_FALSE(r.signaled) << what << ": signal; stderr: " << r.err;
  EXPECT_NE(r.exit_code, 124) << what << ": hung";
  EXPECT_NE(r.exit_code, 0) << what << ": exit 0; stdout: " << r.out;
  EXPECT_NE(r.err.find(fragment), std::string::npos) << what << ": stderr: " << r.err;
  EXPECT_EQ(r.out.find(fragment), std::string::npos) << what << ": the error went to stdout";
}

std::vector<std::vector<std::string>> csvRows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::istringstream ls(line);
    std::string c;
    while (std::getline(ls, c, ',')) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

TEST(Hostile, ArcLengthOfAFarOffFixFinishes) {
  const auto r = runTamarSplit("eval --reference " + hostile("null_island_reference.tum") + " --estimate " +
                               hostile("null_island_estimate.tum") + " --method paper");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  // The far fix is in the answer, not hidden: two ~5800 km chords to (0, 0) and back.
  EXPECT_GT(j["paper_metric"]["reference_length_m"].get<double>(), 1.16e7);
  EXPECT_GT(j["paper_metric"]["max_m"].get<double>(), 1e6);
}

TEST(Hostile, FarWaypointIsAnErrorNamingTheKey) {
  const auto r = runTamarSplit("run " + hostile("scenario_far_waypoint.yaml") + " --out /tmp/tamar-hostile-far");
  expectClearError(r, "route.waypoints_enu_m", "far waypoint");
  EXPECT_NE(r.err.find("50 km"), std::string::npos) << r.err;
}

TEST(Hostile, NegativeIndexOffsetIsAnErrorNamingTheLine) {
  const auto r = runTamarSplit("dump imu file:" + hostile("raw_negative_offset.bin"));
  expectClearError(r, "raw_negative_offset.bin.idx:3", "negative .idx offset");
  EXPECT_TRUE(r.out.empty()) << r.out;  // no CSV header, no partial data
}

TEST(Hostile, NonFiniteSiimu02MessagesAreCountedNeverPassedOn) {
  const auto r = runTamarSplit("dump imu file:" + hostile("siimu02_non_finite.bin"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = csvRows(r.out);
  ASSERT_EQ(rows.size(), 4U) << r.out;  // header + the 3 good messages
  for (const auto& row : rows)
    for (const auto& c : row) EXPECT_EQ(c.find("nan"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("good 3, corrupt 2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("non-finite values 2"), std::string::npos) << r.err;
}

TEST(Hostile, NmeaOutOfRangeIsRejectedByReasonAndTheUbloxEpochKeepsItsAltitude) {
  const auto r = runTamarSplit("dump gps file:" + hostile("nmea_hostile.log"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = csvRows(r.out);
  ASSERT_EQ(rows.size(), 2U) << r.out;  // header + the one sane epoch
  EXPECT_EQ(rows[1][1], "1");
  EXPECT_NEAR(std::stod(rows[1][5]), 35.25 + 50.0, 1e-3);  // MSL + geoid separation, from the later GGA
  EXPECT_NEAR(std::stod(rows[1][6]), 6.03 * 1852.0 / 3600.0, 1e-3);
  EXPECT_EQ(rows[1][9], "9");
  EXPECT_NE(r.err.find("out of range 5"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2x RMC: field 7 (speed knots) is out of range [0, 1000]"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("1x RMC: field 9 (date) is out of range"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("GGA after RMC 1"), std::string::npos) << r.err;
}

TEST(Hostile, RecordedLogRowsThatAreNotFiniteOrGoBackAreSkippedAndCounted) {
  const auto r = runTamarSplit("dump imu log:" + hostile("log_nan_imu"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(csvRows(r.out).size(), 3U) << r.out;  // header + 2 good rows
  EXPECT_NE(r.out.find("\n1000000,"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n4000000,"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("corrupt 3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2 not finite, 1 not increasing in time"), std::string::npos) << r.err;
}

TEST(Hostile, NanInATrajectoryNamesFileAndLine) {
  const auto r = runTamarSplit("eval --reference " + hostile("nan_position.tum") + " --estimate " +
                               hostile("nan_position.tum"));
  expectClearError(r, "nan_position.tum:2", "NaN trajectory");
}

TEST(Hostile, CommandLineNumbersAreValidated) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"render --time nan --out /tmp/tamar-hostile-render", "--time"},
      {"render --time -1 --out /tmp/tamar-hostile-render", "--time"},
      {"render --out ''", "--out"},
      {"run --out ''", "--out"},
      {"emit imu --from sim:calstock --rate-hz -5", "--rate-hz"},
      {"emit imu --from sim:calstock --rate-hz nan", "--rate-hz"},
      {"emit imu --from sim:calstock --corrupt 5", "--corrupt"},
      {"emit imu --from sim:calstock --drop -1", "--drop"},
      {"hil --gps sim:calstock --out ''", "--out"},
      {"hil --gps sim:calstock --out /tmp/x --idle-ms 0", "--idle-ms"},
      {"run --seed -1 --out /tmp/tamar-hostile-run", "--seed"},
      {"emit imu --from sim:calstock --seed -2", "--seed"},
      {"hil --gps sim:calstock --seed -1 --out /tmp/x", "--seed"},
      {"eval --reference " + hostile("null_island_reference.tum") + " --estimate " + hostile("null_island_estimate.tum") +
           " --offset inf",
       "--offset"},
  };
  for (const auto& [args, fragment] : cases) expectClearError(runTamarSplit(args), fragment, args);
}

TEST(Hostile, StudyWhoseRunsAllFailExitsNonZeroAndCountsThem) {
  const fs::path out = fs::temp_directory_path() / ("tamar-hostile-study-" + std::to_string(::getpid()));
  // Every run's scenario is invalid: the study must say so, not exit 0 with empty tables.
  const auto r = runTamarSplit("montecarlo calstock --runs 2 --set duration_s=-1 --out " + out.string(), 120);
  EXPECT_FALSE(r.signaled);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("2 of 2 runs failed"), std::string::npos) << r.err;
  const auto s = nlohmann::json::parse(tamar::test::readFile((out / "summary.json").string()));
  EXPECT_EQ(s["runs_failed"].get<int>(), 2);
  EXPECT_EQ(s["runs_ok"].get<int>(), 0);
  ASSERT_EQ(s["failed_runs"].size(), 2U);
  EXPECT_NE(s["failed_runs"][0]["reason"].get<std::string>().find("duration_s"), std::string::npos);
  fs::remove_all(out);
}

}  // namespace
