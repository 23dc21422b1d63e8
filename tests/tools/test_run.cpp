// `tamar run` end to end, headless: a short scenario (a few seconds of simulated time) with all
// three estimators; files exist, metrics are finite, and a second run is identical.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "tamar/test/process.hpp"

namespace {

namespace fs = std::filesystem;

// The tidal world, under way from the start (no hold at the quay) so that 7 s hold an outage.
const char* kShort = "halton_quay --set duration_s=7 --set outage.start_s=3.5 --set route.start_hold_s=0 --no-plots";

fs::path tempDir(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("tamar_test_run_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}

TEST(ScenarioRun, ShortRunWritesFilesFiniteMetricsAndIsDeterministic) {
  const auto a = tempDir("a"), b = tempDir("b");
  const auto ra = tamar::test::runTamar(std::string("run ") + kShort + " --out " + a.string());
  ASSERT_EQ(ra.exit_code, 0) << ra.output;
  for (const char* f : {"metrics.json", "truth.tum", "gps.tum", "paper.tum", "essential5pt.tum", "opengv2pt.tum",
                        "deadreckoning.tum", "truth_world.csv"})
    EXPECT_TRUE(fs::exists(a / f)) << f;
  // The sensor log, EuRoC layout with the gps0 extension, and the raw streams.
  for (const char* f : {"log/mav0/imu0/data.csv", "log/mav0/gps0/data.csv", "log/raw/siimu02.bin", "log/raw/nmea.txt",
                        "log/recording.json"})
    EXPECT_TRUE(fs::exists(a / f)) << f;
  EXPECT_GT(fs::file_size(a / "log/raw/siimu02.bin"), 68u * 250u * 6u);  // 250 Hz, 68-byte messages, 7 s
  const auto m = nlohmann::json::parse(tamar::test::readFile((a / "metrics.json").string()));
  EXPECT_EQ(m["scenario"], "halton_quay");
  EXPECT_GT(m["frames"].get<int>(), 100);
  EXPECT_GT(m["distance_m"].get<double>(), 10.0);
  EXPECT_GT(m["outage"]["distance_m"].get<double>(), 5.0);
  EXPECT_GT(m["realtime_factor"].get<double>(), 0.0);
  // The metric's floor (truth against the noisy GPS): GPS noise of 1.5 m never scores 0.
  ASSERT_TRUE(m["paper_floor"]["max_m"].is_number()) << m["paper_floor"].dump();
  EXPECT_GT(m["paper_floor"]["max_m"].get<double>(), 0.05);
  for (const char* est : {"paper", "essential5pt", "opengv2pt"}) {
    const auto& e = m["estimators"][est];
    ASSERT_TRUE(e.contains("truth")) << est << ": " << e.dump();
    for (const char* k : {"max_m", "rmse_m", "final_m", "final_pct"})
      EXPECT_TRUE(e["truth"][k].is_number() && std::isfinite(e["truth"][k].get<double>())) << est << " truth." << k;
    ASSERT_TRUE(e.contains("paper_metric")) << est << ": " << e.dump();
    for (const char* k : {"max_m", "mean_m", "rmse_m"})
      EXPECT_TRUE(e["paper_metric"][k].is_number() && std::isfinite(e["paper_metric"][k].get<double>())) << est << " paper_metric." << k;
    EXPECT_TRUE(e["timing"]["median_ms"].is_number()) << est;
    // What the images earn over dead reckoning, which runs by default beside them.
    ASSERT_TRUE(e.contains("vision_gain")) << est << ": " << e.dump();
    EXPECT_TRUE(e["vision_gain"]["final"].is_number()) << est;
    EXPECT_NEAR(e["vision_gain"]["rmse"].get<double>(),
                m["estimators"]["deadreckoning"]["truth"]["rmse_m"].get<double>() / e["truth"]["rmse_m"].get<double>(), 1e-9);
  }
  ASSERT_TRUE(m["estimators"].contains("deadreckoning")) << m["estimators"].dump();
  EXPECT_TRUE(m["estimators"]["deadreckoning"]["truth"]["final_m"].is_number());
  EXPECT_FALSE(m["estimators"]["deadreckoning"].contains("vision_gain"));
  // The world over the outage, from the truth: the ebb at the boat, the wind, speed and crab.
  const auto& w = m["world"];
  EXPECT_GT(w["current_mean_mps"].get<double>(), 0.3) << w.dump();
  EXPECT_GT(w["wind_mean_mps"].get<double>(), 2.0) << w.dump();
  // An outage shorter than one 5 s window has no speed or crab figures: null, never a made-up number.
  for (const char* k : {"sog_min_mps", "sog_max_mps", "crab_deg_min", "crab_deg_max"})
    EXPECT_TRUE(w[k].is_null()) << k << ": " << w.dump();

  const auto rb = tamar::test::runTamar(std::string("run ") + kShort + " --out " + b.string());
  ASSERT_EQ(rb.exit_code, 0) << rb.output;
  for (const char* f : {"truth.tum", "gps.tum", "paper.tum", "essential5pt.tum", "opengv2pt.tum", "deadreckoning.tum",
                        "truth_world.csv", "log/mav0/imu0/data.csv", "log/mav0/gps0/data.csv", "log/raw/siimu02.bin"})
    EXPECT_EQ(tamar::test::readFile((a / f).string()), tamar::test::readFile((b / f).string())) << f;
  auto mb = nlohmann::json::parse(tamar::test::readFile((b / "metrics.json").string()));
  for (const char* est : {"paper", "essential5pt", "opengv2pt"}) {
    EXPECT_EQ(m["estimators"][est]["truth"], mb["estimators"][est]["truth"]) << est;
    EXPECT_EQ(m["estimators"][est]["paper_metric"], mb["estimators"][est]["paper_metric"]) << est;
  }
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(ScenarioRun, BadInputGivesClearErrors) {
  const auto d = tempDir("bad");
  auto r = tamar::test::runTamar("run no_such_scenario --out " + d.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("no_such_scenario"), std::string::npos) << r.output;
  r = tamar::test::runTamar("run halton_quay --set waves.no_such_key=1 --out " + d.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("no_such_key"), std::string::npos) << r.output;
  r = tamar::test::runTamar("run halton_quay --set estimator.min_inliers=5 --out " + d.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("estimator"), std::string::npos) << r.output;
  r = tamar::test::runTamar("run halton_quay --estimators paper,orbslam --out " + d.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("orbslam"), std::string::npos) << r.output;
  fs::remove_all(d);
}

}  // namespace
