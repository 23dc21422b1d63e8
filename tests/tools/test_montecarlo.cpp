#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "montecarlo.hpp"

namespace tamar::tools {
namespace {

RunRow row(int run, const std::string& est, double final_m, double max_m) {
  RunRow r;
  r.run = run;
  r.seed = runSeed(7, run);
  r.estimator = est;
  r.status = "ok";
  r.metrics["truth.final_m"] = final_m;
  r.metrics["paper_metric.max_m"] = max_m;
  return r;
}

TEST(MonteCarlo, SeedsDependOnIndexNotWorker) {
  std::set<std::uint64_t> seen;
  for (int i = 0; i < 1000; ++i) seen.insert(runSeed(42, i));
  EXPECT_EQ(seen.size(), 1000u);
  EXPECT_EQ(runSeed(42, 3), runSeed(42, 3));
  EXPECT_NE(runSeed(42, 3), runSeed(43, 3));
}

TEST(MonteCarlo, EveryRunAssignedExactlyOnceForAnyRankCount) {
  for (int size = 1; size <= 5; ++size) {
    std::multiset<int> all;
    for (int r = 0; r < size; ++r)
      for (int i : runsForRank(17, r, size)) all.insert(i);
    ASSERT_EQ(all.size(), 17u) << size;
    for (int i = 0; i < 17; ++i) EXPECT_EQ(all.count(i), 1u) << "run " << i << " size " << size;
  }
  EXPECT_THROW(runsForRank(3, 2, 2), std::invalid_argument);
}

TEST(MonteCarlo, CsvIsIndependentOfRowOrder) {
  std::vector<RunRow> a = {row(0, "paper", 1.0, 2.0), row(0, "opengv2pt", 3.0, 4.0), row(1, "paper", 0.5, 1.5),
                           row(1, "opengv2pt", 0.25, 9.0)};
  std::vector<RunRow> b = {a[3], a[1], a[2], a[0]};
  EXPECT_EQ(formatRunsCsv(a), formatRunsCsv(b));
  const auto csv = formatRunsCsv(a);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "run,seed,estimator,status,paper_metric.max_m,truth.final_m");
  RunRow missing = row(2, "paper", 1.0, 1.0);
  missing.metrics.erase("paper_metric.max_m");
  EXPECT_NE(formatRunsCsv({missing, a[0]}).find(",nan,"), std::string::npos);
}

TEST(MonteCarlo, SummaryStatisticsAndBestShare) {
  std::vector<RunRow> rows = {row(0, "paper", 1.0, 2.0), row(0, "peer", 3.0, 1.0), row(1, "paper", 2.0, 2.0),
                              row(1, "peer", 5.0, 3.0), row(2, "paper", 3.0, 2.0),
                              row(2, "peer", std::nan(""), 0.5)};
  const auto s = summarise(rows, {"truth.final_m", "paper_metric.max_m"});
  EXPECT_EQ(s["runs"].get<int>(), 3);
  EXPECT_DOUBLE_EQ(s["estimators"]["paper"]["metrics"]["truth.final_m"]["mean"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(s["estimators"]["paper"]["metrics"]["truth.final_m"]["median"].get<double>(), 2.0);
  EXPECT_NEAR(s["estimators"]["paper"]["metrics"]["truth.final_m"]["p90"].get<double>(), 2.8, 1e-12);
  EXPECT_EQ(s["estimators"]["peer"]["metrics"]["truth.final_m"]["n"].get<int>(), 2);  // NaN skipped
  // truth.final_m: paper wins all three (peer's NaN counts against it).
  EXPECT_DOUBLE_EQ(s["best_share"]["truth.final_m"]["paper"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(s["best_share"]["truth.final_m"]["peer"].get<double>(), 0.0);
  // paper_metric.max_m: peer wins runs 0 and 2, paper run 1.
  EXPECT_NEAR(s["best_share"]["paper_metric.max_m"]["peer"].get<double>(), 2.0 / 3.0, 1e-12);
  EXPECT_FALSE(s.contains("beats_deadreckoning_share"));  // no baseline in this study
}

TEST(MonteCarloSummary, ShareOfRunsBeatingDeadReckoning) {
  // truth.final_m per run: paper 1, 2, 3; peer 3, nan, 0.5; deadreckoning 2, 2, 1.
  std::vector<RunRow> rows = {row(0, "paper", 1.0, 0.0),         row(0, "peer", 3.0, 0.0),
                              row(0, "deadreckoning", 2.0, 0.0), row(1, "paper", 2.0, 0.0),
                              row(1, "peer", std::nan(""), 0.0), row(1, "deadreckoning", 2.0, 0.0),
                              row(2, "paper", 3.0, 0.0),         row(2, "peer", 0.5, 0.0),
                              row(2, "deadreckoning", 1.0, 0.0)};
  const auto s = summarise(rows, {"truth.final_m", "paper_metric.max_m"});
  const auto& b = s["beats_deadreckoning_share"]["truth.final_m"];
  EXPECT_NEAR(b["paper"].get<double>(), 1.0 / 3.0, 1e-12);  // run 0 only (a tie does not beat it)
  EXPECT_NEAR(b["peer"].get<double>(), 1.0 / 3.0, 1e-12);   // run 2 (its NaN counts against it)
  EXPECT_FALSE(b.contains("deadreckoning"));
  EXPECT_FALSE(s["beats_deadreckoning_share"].contains("paper_metric.max_m"));  // truth metrics only
}

TEST(MonteCarlo, RowJsonRoundTripIsExact) {
  RunRow r = row(4, "paper", 0.1 + 0.2, 1.0 / 3.0);
  r.metrics["x"] = std::nan("");
  const RunRow back = runRowFromJson(nlohmann::json::parse(toJson(r).dump()));
  EXPECT_EQ(back.seed, r.seed);
  EXPECT_EQ(back.metrics.at("truth.final_m"), r.metrics.at("truth.final_m"));
  EXPECT_EQ(back.metrics.at("paper_metric.max_m"), r.metrics.at("paper_metric.max_m"));
  EXPECT_TRUE(std::isnan(back.metrics.at("x")));
}

TEST(MonteCarlo, StudyRunJsonRoundTripIsExact) {
  StudyRun run;
  run.run = 7;
  run.seed = 0xFFFFFFFFFFFFFFF1ULL;  // above 2^63: must survive as unsigned
  run.rank = 1;
  run.wall_s = 12.25;
  run.rows = {row(7, "paper", 0.1 + 0.2, 1.0 / 3.0), row(7, "opengv2pt", 5.0, 6.0)};
  run.paper_errors_m["paper"] = {0.0, 1.0 / 7.0, 2.5};
  run.median_ms["paper"] = 12.5;
  run.median_ms["opengv2pt"] = std::nan("");
  const StudyRun back = studyRunFromJson(nlohmann::json::parse(toJson(run).dump()));
  EXPECT_EQ(back.run, 7);
  EXPECT_EQ(back.seed, run.seed);
  EXPECT_EQ(back.rank, 1);
  EXPECT_EQ(back.wall_s, 12.25);
  ASSERT_EQ(back.rows.size(), 2U);
  EXPECT_EQ(back.rows[0].estimator, "paper");
  EXPECT_EQ(back.rows[0].metrics.at("truth.final_m"), 0.1 + 0.2);
  EXPECT_EQ(back.paper_errors_m.at("paper"), run.paper_errors_m.at("paper"));
  EXPECT_EQ(back.median_ms.at("paper"), 12.5);
  EXPECT_TRUE(std::isnan(back.median_ms.at("opengv2pt")));
}

}  // namespace
}  // namespace tamar::tools
