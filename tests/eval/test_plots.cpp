// The plot helper and scripts: PNGs are written (and are PNGs), script failures and a missing
// interpreter are reported clearly. Skipped with a message where matplotlib is absent.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "tamar/eval/plots.hpp"

namespace tamar::eval {
namespace {

namespace fs = std::filesystem;

bool isNonEmptyPng(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  const char expected[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};
  return in.gcount() == 8 && std::equal(sig, sig + 8, expected) && fs::file_size(p) > 2000;
}

class EvalPlots : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto cap = probePlotting();
    if (!cap.available) GTEST_SKIP() << "plotting unavailable: " << cap.detail;
    dir_ = fs::temp_directory_path() / ("tamar_eval_plots_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  fs::path dir_;
};

TEST_F(EvalPlots, RunTripletAndTruthPlotsOverABackgroundMap) {
  std::vector<Eigen::Vector2d> ref, est;
  for (int k = 0; k < 200; ++k) {
    const double s = k * 0.03;
    ref.emplace_back(50.0 * s, 20.0 * std::sin(s));
    est.emplace_back(0.9 * 50.0 * s + 0.3 * std::sin(7 * s), 0.9 * 20.0 * std::sin(s) + 0.02 * k);
  }
  const auto paper = evaluatePaperMetric(ref, est, PaperMetricOptions{});
  Trajectory truth, estimate;
  for (int k = 0; k < 200; ++k) {
    StampedPose p;
    p.t_ns = k * 100'000'000LL;
    p.p_body_in_world_m << ref[static_cast<std::size_t>(k)], 0.0;
    truth.poses.push_back(p);
    p.p_body_in_world_m.x() += 0.01 * k;
    estimate.poses.push_back(p);
  }
  const auto tr = evaluateAgainstTruth(truth, estimate, TruthOptions{});
  cv::Mat map(120, 200, CV_8UC3, cv::Scalar(120, 160, 90));
  ASSERT_TRUE(cv::imwrite((dir_ / "map.png").string(), map));
  RunPlotInput in;
  in.paper = &paper;
  in.truth = &tr;
  in.title = "synthetic";
  in.background = MapBackground{dir_ / "map.png", -20.0, 320.0, -60.0, 60.0};
  const auto pngs = plotRun(in, dir_ / "run");
  ASSERT_EQ(pngs.size(), 4u);
  for (const auto& p : pngs) EXPECT_TRUE(isNonEmptyPng(p)) << p;
  EXPECT_TRUE(fs::exists(dir_ / "run" / "paper_samples.csv"));
}

TEST_F(EvalPlots, SeveralRunsInOneInterpreterAndABadOneCostsTheOthersNothing) {
  std::vector<Eigen::Vector2d> ref, est;
  for (int k = 0; k < 100; ++k) {
    ref.emplace_back(0.5 * k, 3.0 * std::sin(0.05 * k));
    est.emplace_back(0.5 * k, 3.0 * std::sin(0.05 * k) + 0.01 * k);
  }
  const auto paper = evaluatePaperMetric(ref, est, PaperMetricOptions{});
  const PaperMetricResult empty;  // no samples: plot_run.py refuses it
  RunPlotInput good, bad;
  good.paper = &paper;
  good.title = "good";
  bad.paper = &empty;
  bad.title = "bad";
  const auto plots = plotRuns({good, bad, good}, {dir_ / "a", dir_ / "b", dir_ / "c"});
  ASSERT_EQ(plots.size(), 3u);
  for (std::size_t i : {0u, 2u}) {
    EXPECT_TRUE(plots[i].error.empty()) << plots[i].error;
    ASSERT_EQ(plots[i].pngs.size(), 3u);
    for (const auto& p : plots[i].pngs) EXPECT_TRUE(isNonEmptyPng(p)) << p;
  }
  EXPECT_TRUE(plots[1].pngs.empty());
  EXPECT_NE(plots[1].error.find("no samples"), std::string::npos) << plots[1].error;
  EXPECT_THROW(plotRuns({bad}, {dir_ / "d"}), std::runtime_error) << "nothing plotted: an error";
  EXPECT_THROW(plotRuns({good}, {dir_ / "a", dir_ / "b"}), std::invalid_argument);
}

TEST_F(EvalPlots, MonteCarloDistributionAndEstimatorComparison) {
  std::vector<std::vector<double>> runs(3);
  for (std::size_t r = 0; r < runs.size(); ++r)
    for (int k = 0; k < 300; ++k) runs[r].push_back(0.5 + std::fmod(0.37 * k * (r + 1), 3.0));
  writeErrorDistributionCsv(runs, dir_ / "errors.csv");
  std::vector<double> all;
  for (const auto& r : runs) all.insert(all.end(), r.begin(), r.end());
  const auto fit = fitChiSquare(all);
  plotErrorDistribution(dir_ / "errors.csv", dir_ / "mc.png", "Monte-Carlo", PlotOptions{}, &fit);
  EXPECT_TRUE(isNonEmptyPng(dir_ / "mc.png"));
  {
    std::ofstream out(dir_ / "cmp.csv");
    out << "estimator,run,value\n";
    for (int r = 0; r < 10; ++r) out << "paper," << r << ',' << 1.0 + 0.1 * r << "\nopencv5pt," << r << ',' << 2.0 + 0.2 * r << '\n';
  }
  plotEstimatorComparison(dir_ / "cmp.csv", dir_ / "cmp.png", "max error per run", "max error (m)");
  EXPECT_TRUE(isNonEmptyPng(dir_ / "cmp.png"));
}

TEST_F(EvalPlots, FailuresAreReportedClearly) {
  {
    std::ofstream out(dir_ / "bad.csv");
    out << "estimator,value\npaper,1\n";
  }
  try {
    plotEstimatorComparison(dir_ / "bad.csv", dir_ / "bad.png", "t", "m");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing column 'run'"), std::string::npos) << e.what();
  }
  PlotOptions no_python;
  no_python.python = "/nonexistent/python3";
  EXPECT_FALSE(probePlotting(no_python).available);
  try {
    plotEstimatorComparison(dir_ / "bad.csv", dir_ / "bad.png", "t", "m", no_python);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not an executable"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tamar::eval
