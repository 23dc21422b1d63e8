// The run folder as a user gets it, end to end on one short run: `tamar run` without --out
// (runs/<scenario>-s<seed>-<n>/), its report (every image loads in headless Chromium, no script
// error, it speaks of affine scale, statuses and the floor), its log as a EuRoC dataset
// (sensor.yaml keys, 17-column ground truth, Kalibr files), `tamar replay --calib` of that
// dataset within 1e-6 m of the run, replay refusing a log without calibration, and a 2-run study
// writing its report.html.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tamar/test/process.hpp"

namespace {

namespace fs = std::filesystem;

fs::path tempDir(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("tamar_test_report_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::vector<std::array<double, 4>> readTum(const fs::path& p) {
  std::vector<std::array<double, 4>> out;
  std::istringstream in(tamar::test::readFile(p.string()));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::array<double, 4> v{};
    ls >> v[0] >> v[1] >> v[2] >> v[3];
    out.push_back(v);
  }
  return out;
}

std::string run(const std::string& cmd) {
  std::string out;
  if (FILE* p = popen((cmd + " 2>&1").c_str(), "r")) {
    std::array<char, 4096> buf{};
    while (std::fgets(buf.data(), static_cast<int>(buf.size()), p) != nullptr) out += buf.data();
    pclose(p);
  }
  return out;
}

/// Loads `html` in headless Chromium with a probe script prepended: "IMAGES n BROKEN b ERRORS e".
/// Empty when Chromium is absent.
std::string browserCheck(const fs::path& html, const fs::path& profile) {
  if (run("command -v chromium").empty()) return {};
  std::string page = tamar::test::readFile(html.string());
  const std::string probe =
      "<script>var tamarErrors=[];window.addEventListener('error',function(e){tamarErrors.push(String(e.message||"
      "e.target.src));},true);window.addEventListener('load',function(){var im=document.images,b=0;for(var i=0;i<"
      "im.length;i++){if(!(im[i].complete&&im[i].naturalWidth>0))b++;}var p=document.createElement('pre');p.id="
      "'tamar-probe';p.textContent='IMAGES '+im.length+' BROKEN '+b+' ERRORS '+tamarErrors.length+' '+tamarErrors."
      "join('|');document.body.appendChild(p);});</script>";
  const auto at = page.find("<head>");
  if (at == std::string::npos) return "no <head> in " + html.string();
  page.insert(at + 6, probe);
  const fs::path probed = html.parent_path() / (".probe_" + html.filename().string());
  {
    std::ofstream f(probed);
    f << page;
  }
  const std::string dom = run("timeout 120 chromium --headless --no-sandbox --disable-gpu --user-data-dir=" +
                              profile.string() + " --virtual-time-budget=15000 --dump-dom 'file://" +
                              fs::absolute(probed).string() + "'");
  fs::remove(probed);
  const std::string mark = "id=\"tamar-probe\">";
  const auto p = dom.find(mark);
  if (p == std::string::npos) return "no probe result in: " + dom.substr(0, 2000);
  return dom.substr(p + mark.size(), dom.find('<', p + mark.size()) - p - mark.size());
}

void expectBrowserLoads(const fs::path& html, const fs::path& profile, int min_images) {
  const std::string r = browserCheck(html, profile);
  if (r.empty()) {
    std::printf("SKIPPED browser check of %s: chromium is not installed (tools/install-deps installs it)\n",
                html.c_str());
    return;
  }
  int images = -1, broken = -1, errors = -1;
  ASSERT_EQ(std::sscanf(r.c_str(), "IMAGES %d BROKEN %d ERRORS %d", &images, &broken, &errors), 3) << r;
  EXPECT_GE(images, min_images) << r;
  EXPECT_EQ(broken, 0) << r;
  EXPECT_EQ(errors, 0) << r;
}

void expectKeys(const fs::path& file, const std::vector<std::string>& keys) {
  const std::string text = tamar::test::readFile(file.string());
  ASSERT_FALSE(text.empty()) << file;
  for (const auto& k : keys) EXPECT_NE(text.find(k + ":"), std::string::npos) << file << " lacks " << k;
}

TEST(RunFolder, DefaultFolderReportDatasetAndReplay) {
  const fs::path cwd = tempDir("run");
  const fs::path old = fs::current_path();
  fs::current_path(cwd);
  const auto r = tamar::test::runTamar(
      "run halton_quay --set duration_s=5 --set outage.start_s=2.5 --set route.start_hold_s=0 --frames");
  fs::current_path(old);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const fs::path dir = cwd / "runs/halton_quay-s1-1";
  EXPECT_NE(r.output.find("runs/halton_quay-s1-1"), std::string::npos) << r.output;  // says where
  EXPECT_NE(r.output.find("final error [m]"), std::string::npos) << r.output;        // columns with units
  ASSERT_TRUE(fs::exists(dir / "report.html")) << r.output;
  for (const char* f : {"overview_map.png", "truth_error_overlay.png", "paper_metric_overlay.png",
                        "frames/outage_start.png", "frames/outage_end.png", "plots/paper/trajectories.png"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;

  // The overview map draws only the fixes the estimators were given as GPS fixes; those withheld
  // in the outage (from 2.5 s) are drawn apart, labelled withheld.
  auto stamps = [](const fs::path& tum) {
    std::vector<double> t;
    std::istringstream in(tamar::test::readFile(tum.string()));
    for (std::string line; std::getline(in, line);)
      if (!line.empty() && line[0] != '#') t.push_back(std::stod(line));
    return t;
  };
  const auto all = stamps(dir / "gps.tum"), given = stamps(dir / "gps_received.tum");
  const auto in_outage = std::count_if(all.begin(), all.end(), [](double t) { return t >= 2.5; });
  EXPECT_GE(in_outage, 2);  // 1 Hz
  for (double t : given) EXPECT_LT(t, 2.5) << "a fix given to the estimators in the outage";
  EXPECT_GE(given.size(), 2u);
  const auto map = nlohmann::json::parse(tamar::test::readFile((dir / "overview_map.json").string()));
  EXPECT_EQ(map["gps_received"].get<std::size_t>(), given.size());
  EXPECT_EQ(map["gps_withheld"].get<std::size_t>(), all.size() - given.size());
  EXPECT_GE(map["gps_withheld"].get<long>(), in_outage);
  EXPECT_EQ(map["gps_received_source"], "gps_received.tum");

  // The report speaks of what the paper metric hides.
  const std::string html = tamar::test::readFile((dir / "report.html").string());
  for (const char* s : {"affine_scale", "paper_floor", "frames gps_anchored", "health", "healthy", "withheld",
                        "gps_received.tum", "tamar, essential5pt, opengv2pt tracked each frame once"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  const auto m = nlohmann::json::parse(tamar::test::readFile((dir / "metrics.json").string()));
  for (const auto& [name, e] : m["estimators"].items()) {
    EXPECT_TRUE(e["paper_metric"]["affine_scale"].is_number()) << name;
    EXPECT_FALSE(e.contains("paper")) << name << ": the metric block is paper_metric";
    EXPECT_TRUE(e["health"]["verdict"].is_string()) << name;
  }
  expectBrowserLoads(dir / "report.html", cwd / "chromium-profile", 10);

  // The log is a EuRoC dataset.
  const fs::path log = dir / "log";
  expectKeys(log / "mav0/cam0/sensor.yaml", {"T_BS", "rate_hz", "resolution", "camera_model", "intrinsics",
                                             "distortion_model", "distortion_coefficients"});
  expectKeys(log / "mav0/imu0/sensor.yaml", {"T_BS", "rate_hz", "gyroscope_noise_density", "gyroscope_random_walk",
                                             "accelerometer_noise_density", "accelerometer_random_walk"});
  expectKeys(log / "kalibr/camchain-imucam.yaml",
             {"cam0", "T_cam_imu", "camera_model", "intrinsics", "distortion_model", "distortion_coeffs", "resolution"});
  expectKeys(log / "kalibr/imu.yaml", {"imu0", "accelerometer_noise_density", "accelerometer_random_walk",
                                       "gyroscope_noise_density", "gyroscope_random_walk", "update_rate"});
  std::istringstream gt(tamar::test::readFile((log / "mav0/state_groundtruth_estimate0/data.csv").string()));
  std::string line;
  int rows = 0;
  while (std::getline(gt, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 16) << line;
    if (line[0] != '#') ++rows;
  }
  EXPECT_GT(rows, 450);  // 100 Hz over 5 s

  // Replay of the dataset with its own calibration gives the run's estimate.
  const auto rp = tamar::test::runTamar("replay " + log.string() + " --calib " + log.string() +
                                        " --estimator paper --out " + (cwd / "replay").string());
  ASSERT_EQ(rp.exit_code, 0) << rp.output;
  const auto a = readTum(dir / "paper.tum"), b = readTum(cwd / "replay/trajectory.tum");
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GE(a.size(), 100u);  // 20 frames/s over 5 s
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i][0], b[i][0]) << i;
    worst = std::max(worst, std::hypot(a[i][1] - b[i][1], a[i][2] - b[i][2], a[i][3] - b[i][3]));
  }
  EXPECT_LT(worst, 1e-6);

  // Without calibration, replay refuses instead of assuming defaults.
  const fs::path bare = cwd / "bare";
  fs::create_directories(bare);
  fs::copy(log / "mav0", bare / "mav0", fs::copy_options::recursive);
  fs::remove(bare / "mav0/cam0/sensor.yaml");
  const auto rb = tamar::test::runTamar("replay " + bare.string() + " --estimator paper");
  EXPECT_NE(rb.exit_code, 0) << rb.output;
  EXPECT_NE(rb.output.find("calibration"), std::string::npos) << rb.output;
  fs::remove_all(cwd);
}

TEST(StudyFolder, TwoRunStudyWritesItsReport) {
  const fs::path out = tempDir("study");
  const auto r = tamar::test::runTamar("montecarlo halton_quay --runs 2 --estimators paper,deadreckoning --keep-runs "
                                       "--set duration_s=4 --set outage.start_s=2 --set route.start_hold_s=0 --vary gps.horizontal_noise_m=1:2 "
                                       "--out " +
                                       out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::exists(out / "report.html")) << r.output;
  const std::string html = tamar::test::readFile((out / "report.html").string());
  for (const char* s : {"best_share", "study_truth.final_m.png", "scatter_gps.horizontal_noise_m.png",
                        "runs/run_00000/"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  EXPECT_NE(tamar::test::readFile((out / "runs.csv").string()).find("paper_metric.max_m"), std::string::npos);
  expectBrowserLoads(out / "report.html", out / "chromium-profile", 5);
  fs::remove_all(out);
}

}  // namespace
