// `tamar run` end to end, headless: a short scenario (a few seconds of simulated time) with all
// three estimators; files exist, metrics are finite, and a second run is identical.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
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

/// metrics.json without what measures the machine rather than the run: wall time, render and
/// estimator timing, how the frames were made (pipeline, frame cache).
nlohmann::json withoutTiming(nlohmann::json m) {
  for (const char* k : {"wall_s", "realtime_factor", "render_ms_mean", "pipeline", "frame_cache"}) m.erase(k);
  for (auto& [name, e] : m["estimators"].items()) e.erase("timing");
  return m;
}

/// Every file of run folder `b` is byte-identical to `a`'s (metrics.json: apart from timing).
void expectSameRunFolder(const fs::path& a, const fs::path& b) {
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const auto rel = fs::relative(e.path(), a);
    ++files;
    ASSERT_TRUE(fs::exists(b / rel)) << rel;
    if (rel == "metrics.json") {
      EXPECT_EQ(withoutTiming(nlohmann::json::parse(tamar::test::readFile(e.path().string()))),
                withoutTiming(nlohmann::json::parse(tamar::test::readFile((b / rel).string()))));
    } else {
      EXPECT_EQ(tamar::test::readFile(e.path().string()), tamar::test::readFile((b / rel).string())) << rel;
    }
  }
  EXPECT_GT(files, 10u);
}

// The pipelined run (the renderer a frame or more ahead, in its own thread) gives exactly what
// the serial order gives: every trajectory, the log, and the metrics apart from timing. The serial
// run also tracks apart (--no-shared-tracks): tracking once for tamar and the peers changes nothing.
TEST(ScenarioRun, PipelinedRunIsIdenticalToTheSerialOrder) {
  const auto serial = tempDir("serial"), piped = tempDir("piped");
  const auto rs =
      tamar::test::runTamar(std::string("run ") + kShort + " --no-pipeline --no-shared-tracks --out " + serial.string());
  ASSERT_EQ(rs.exit_code, 0) << rs.output;
  const auto rp = tamar::test::runTamar(std::string("run ") + kShort + " --out " + piped.string());
  ASSERT_EQ(rp.exit_code, 0) << rp.output;
  expectSameRunFolder(serial, piped);
  const auto ms = nlohmann::json::parse(tamar::test::readFile((serial / "metrics.json").string()));
  const auto mp = nlohmann::json::parse(tamar::test::readFile((piped / "metrics.json").string()));
  EXPECT_FALSE(ms["pipeline"]["threaded"].get<bool>());
  EXPECT_TRUE(mp["pipeline"]["threaded"].get<bool>());
  EXPECT_EQ(mp["pipeline"]["frames_rendered"], mp["frames"]);
  EXPECT_EQ(ms["pipeline"]["draw_threads"].get<int>(), 0);
  EXPECT_EQ(mp["pipeline"]["draw_threads"].get<int>(), 2);  // the default: two scenes drawing at once
  EXPECT_EQ(ms["pipeline"]["shared_tracks"], nlohmann::json::array());
  EXPECT_EQ(mp["pipeline"]["shared_tracks"], nlohmann::json::parse(R"([["tamar", "essential5pt", "opengv2pt"]])"));
  // One draw thread (the renderer's worker draws, another finishes): the same again.
  const auto one = tempDir("piped1");
  const auto r1 = tamar::test::runTamar(std::string("run ") + kShort + " --draw-threads 1 --out " + one.string());
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  expectSameRunFolder(serial, one);
  const auto m1 = nlohmann::json::parse(tamar::test::readFile((one / "metrics.json").string()));
  EXPECT_EQ(m1["pipeline"]["draw_threads"].get<int>(), 1);
  fs::remove_all(serial);
  fs::remove_all(piped);
  fs::remove_all(one);
}

// --frame-cache: a second run reads every frame back and is identical; truncated and corrupt
// entries are counted, logged and rendered again (the output still identical); with --frames
// the labels come from the cache too.
TEST(ScenarioRun, FrameCacheGivesTheSameRunAndRecoversFromBadEntries) {
  const auto cache = tempDir("cache"), first = tempDir("cache1"), second = tempDir("cache2"), third = tempDir("cache3");
  const std::string run = std::string("run ") + kShort + " --frame-cache " + cache.string();
  const auto r1 = tamar::test::runTamar(run + " --out " + first.string());
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  const auto m1 = nlohmann::json::parse(tamar::test::readFile((first / "metrics.json").string()));
  const auto frames = m1["frames"].get<std::uint64_t>();
  EXPECT_EQ(m1["frame_cache"]["hits"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(m1["frame_cache"]["writes"].get<std::uint64_t>(), frames);
  EXPECT_GT(m1["frame_cache"]["size_bytes"].get<std::uint64_t>(), frames * 800u * 600u);
  EXPECT_NE(r1.output.find("frame cache"), std::string::npos) << r1.output;

  // Another estimator option: the same frames.
  const auto r2 = tamar::test::runTamar(run + " --out " + second.string());
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  expectSameRunFolder(first, second);
  const auto m2 = nlohmann::json::parse(tamar::test::readFile((second / "metrics.json").string()));
  EXPECT_EQ(m2["frame_cache"]["hits"].get<std::uint64_t>(), frames);
  EXPECT_EQ(m2["frame_cache"]["misses"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(m2["pipeline"]["frames_rendered"].get<std::uint64_t>(), 0u);

  // Damage two entries in the middle of the run: one truncated, one with a byte flipped.
  const fs::path dir = cache / m1["frame_cache"]["key"].get<std::string>();
  const fs::path e40 = dir / "000040.frame", e41 = dir / "000041.frame";
  fs::resize_file(e40, fs::file_size(e40) / 3);
  {
    std::fstream f(e41, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(300000);
    const char c = static_cast<char>(f.get());
    f.seekp(300000);
    f.put(static_cast<char>(c ^ 0x10));
  }
  const auto r3 = tamar::test::runTamar(run + " --out " + third.string());
  ASSERT_EQ(r3.exit_code, 0) << r3.output;
  expectSameRunFolder(first, third);
  const auto m3 = nlohmann::json::parse(tamar::test::readFile((third / "metrics.json").string()));
  EXPECT_EQ(m3["frame_cache"]["corrupt"].get<std::uint64_t>(), 2u) << m3["frame_cache"].dump();
  EXPECT_EQ(m3["frame_cache"]["hits"].get<std::uint64_t>(), frames - 2);
  EXPECT_EQ(m3["pipeline"]["frames_rendered"].get<std::uint64_t>(), 2u);
  EXPECT_EQ(m3["pipeline"]["catch_up_renders"].get<std::uint64_t>(), 40u);  // frames 0..39 again, to reach frame 40
  EXPECT_NE(r3.output.find("000040.frame is corrupt"), std::string::npos) << r3.output;
  EXPECT_NE(r3.output.find("000041.frame is corrupt"), std::string::npos) << r3.output;
  for (const auto& d : {first, second, third}) fs::remove_all(d);

  // --frames: the frames and labels in the log are those of a run without the cache, when rendered
  // into the cache and when read back from it.
  const std::string short_frames =
      "run halton_quay --set duration_s=2 --set route.start_hold_s=0 --no-plots --estimators deadreckoning --frames";
  const auto plain = tempDir("frames0"), fa = tempDir("frames1"), fb = tempDir("frames2");
  ASSERT_EQ(tamar::test::runTamar(short_frames + " --out " + plain.string()).exit_code, 0);
  const auto ra = tamar::test::runTamar(short_frames + " --frame-cache " + cache.string() + " --out " + fa.string());
  ASSERT_EQ(ra.exit_code, 0) << ra.output;
  const auto rb = tamar::test::runTamar(short_frames + " --frame-cache " + cache.string() + " --out " + fb.string());
  ASSERT_EQ(rb.exit_code, 0) << rb.output;
  expectSameRunFolder(plain, fa);
  expectSameRunFolder(plain, fb);
  const auto mb = nlohmann::json::parse(tamar::test::readFile((fb / "metrics.json").string()));
  EXPECT_EQ(mb["frame_cache"]["hits"], mb["frames"]) << mb["frame_cache"].dump();
  EXPECT_TRUE(fs::exists(fb / "log/mav0/cam0/labels"));
  for (const auto& d : {cache, plain, fa, fb}) fs::remove_all(d);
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
  r = tamar::test::runTamar("run halton_quay --draw-threads 17 --out " + d.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--draw-threads"), std::string::npos) << r.output;
  fs::remove_all(d);
}

}  // namespace
