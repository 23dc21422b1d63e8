// `tamar replay DIR [--calib DIR|sim:SCENARIO] [--estimator NAME] [--out DIR]`: runs the estimator on a recorded log (ours or a EuRoC folder),
// deterministically, and reports against GPS where the log has it. A live recording replays in
// the order its estimator got the messages (arrival.csv), with its calibration and world origin
// (recording.json), so it gives the live result again; other logs are merged by timestamp.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "estimator_config.hpp"
#include "estimator_registry.hpp"
#include "scenario_setup.hpp"
#include "tamar/eval/io.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/hil/session.hpp"

namespace tamar::tools {

namespace fs = std::filesystem;

/// Reads the numbers of a `key: [a, b, ...]` list from a Kalibr/EuRoC sensor.yaml (which starts
/// with an OpenCV "%YAML:1.0" directive yaml-cpp rejects, and may wrap lists over lines).
std::vector<double> eurocYamlList(const fs::path& yaml, const std::string& key) {
  std::ifstream f(yaml);
  if (!f) return {};
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string text = ss.str();
  const auto at = text.find("\n" + key + ":");
  if (at == std::string::npos) return {};
  const auto open = text.find('[', at);
  const auto close = text.find(']', open);
  if (open == std::string::npos || close == std::string::npos) return {};
  std::vector<double> out;
  std::string body = text.substr(open + 1, close - open - 1);
  for (char& ch : body)
    if (ch == ',' || ch == '\n') ch = ' ';
  std::istringstream ls(body);
  double v = 0;
  while (ls >> v) out.push_back(v);
  return out;
}

namespace {

/// `key`'s list in `yaml`, of exactly `n` numbers; throws naming the file and key otherwise.
std::vector<double> requiredList(const fs::path& yaml, const std::string& key, std::size_t n) {
  if (!fs::exists(yaml))
    throw std::invalid_argument("calibration: " + yaml.string() +
                                " not found: this log has no calibration (give --calib with a EuRoC folder "
                                "holding mav0/cam0/sensor.yaml and mav0/imu0/sensor.yaml, or sim:SCENARIO)");
  auto v = eurocYamlList(yaml, key);
  if (v.size() != n)
    throw std::invalid_argument("calibration: " + yaml.string() + ": key '" + key + "' needs " + std::to_string(n) +
                                " numbers, found " + std::to_string(v.size()));
  return v;
}

Eigen::Isometry3d tbs(const fs::path& yaml) {
  const auto d = requiredList(yaml, "  data", 16);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) T.matrix()(r, c) = d[static_cast<std::size_t>(4 * r + c)];
  return T;
}

}  // namespace

DatasetCalibration readDatasetCalibration(const fs::path& dir) {
  const fs::path cam = dir / "mav0/cam0/sensor.yaml";
  const auto res = requiredList(cam, "resolution", 2);
  const auto k = requiredList(cam, "intrinsics", 4);
  const auto d = requiredList(cam, "distortion_coefficients", 4);
  DatasetCalibration c;
  c.camera.width_px = static_cast<int>(res[0]);
  c.camera.height_px = static_cast<int>(res[1]);
  c.camera.fx_px = k[0];
  c.camera.fy_px = k[1];
  c.camera.cx_px = k[2];
  c.camera.cy_px = k[3];
  c.camera.k1 = d[0];
  c.camera.k2 = d[1];
  c.camera.p1 = d[2];
  c.camera.p2 = d[3];
  c.T_body_cam = tbs(cam);
  c.T_body_imu = tbs(dir / "mav0/imu0/sensor.yaml");  // EuRoC: body = imu (identity)
  return c;
}

EstimatorConfig estimatorConfigForDataset(const fs::path& calib_dir, const fs::path& tuning_dir) {
  const DatasetCalibration cal = readDatasetCalibration(calib_dir);
  EstimatorConfig base;
  const fs::path tuning = tuning_dir / "tamar/estimator.yaml";
  if (fs::exists(tuning)) {
    YAML::Node node;
    try {
      node = YAML::LoadFile(tuning.string());
    } catch (const YAML::Exception& e) {
      throw std::invalid_argument(tuning.string() + ": " + e.what());
    }
    base = loadEstimatorConfig(node, tuning.string());
  } else {
    std::fprintf(stderr, "replay: %s absent: the estimators' default tuning (docs/estimator.md)\n", tuning.c_str());
  }
  // docs/conventions.md: R_cam_imu = R_body_cam^T R_body_imu.
  return withCalibration(base, cal.camera, cal.T_body_cam, cal.T_body_imu);
}

nlohmann::json sessionSummary(const hil::SessionResult& r) {
  nlohmann::json j;
  j["imu"] = r.imu;
  j["gps"] = r.gps;
  j["frames"] = r.frames;
  std::map<std::string, int> status;
  for (const auto& p : r.poses) ++status[std::string(toString(p.status))];
  j["status"] = status;
  // Against GPS: the error of each pose at a valid fix within 50 ms (only meaningful outside an outage).
  double max_err = 0, sum_err = 0;
  int n = 0;
  std::size_t gi = 0;
  for (const auto& p : r.poses) {
    while (gi + 1 < r.gps_track_world.size() &&
           std::llabs(r.gps_track_world[gi + 1].first - p.t_ns) <= std::llabs(r.gps_track_world[gi].first - p.t_ns))
      ++gi;
    if (gi < r.gps_track_world.size() && std::llabs(r.gps_track_world[gi].first - p.t_ns) < 50'000'000) {
      const double e = (p.T_world_cam.translation() - r.gps_track_world[gi].second).head<2>().norm();
      max_err = std::max(max_err, e);
      sum_err += e;
      ++n;
    }
  }
  if (n > 0) j["vs_gps"] = {{"poses", n}, {"max_m", max_err}, {"mean_m", sum_err / n}};
  for (const auto& [name, c] : r.counters)
    j["sources"][name] = {{"delivered", c.delivered}, {"corrupt", c.corrupt}, {"dropped", c.dropped}, {"detail", c.detail}};
  if (!r.warnings.empty()) j["warnings"] = r.warnings;
  if (r.max_reorder_wait_ms > 0)
    j["reorder"] = {{"reordered", r.reordered},
                    {"released_by_window", r.released_by_window},
                    {"out_of_order", r.out_of_order},
                    {"max_wait_ms", r.max_reorder_wait_ms}};
  if (!r.poses.empty()) {
    const auto t = r.poses.back().T_world_cam.translation();
    j["final_position_m"] = {t.x(), t.y(), t.z()};
  }
  return j;
}

namespace {

struct ReplayArgs {
  std::string dir, out, calib, order = "auto", estimator = "paper";
};

/// The estimators' options for a replay: rebuilt from the scenario for `sim:`, else read from a
/// dataset (calibration from its sensor.yaml, tuning from the log's tamar/estimator.yaml).
EstimatorConfig replayConfig(const ReplayArgs& a, const hil::EurocLog& log, const std::string& calib,
                             hil::SessionOptions& so) {
  if (calib.rfind("sim:", 0) == 0) {
    // The recording's overrides (and seed) belong to its own calibration source only.
    const auto overrides = calib == log.calibration_source ? log.calibration_overrides : std::vector<std::string>{};
    const sim::Scenario sc = loadScenarioFor(calib.substr(4), overrides, std::nullopt);
    const auto cal = calibrationFor(sc);
    so.origin = cal.origin;
    return withCalibration(loadEstimatorConfig(sc.estimator, sc.source), cal.camera, cal.T_body_cam, cal.T_body_imu);
  }
  if (calib.empty())
    throw std::invalid_argument("tamar replay: " + a.dir +
                                " has no calibration (no mav0/cam0/sensor.yaml, no recorded source): give --calib "
                                "DIR (a EuRoC folder) or --calib sim:SCENARIO; defaults are never assumed");
  return estimatorConfigForDataset(calib, a.dir);
}

int runReplay(const ReplayArgs& a) {
  auto log = std::make_shared<const hil::EurocLog>(hil::loadEurocLog(a.dir));
  std::fprintf(stderr, "replay %s: %zu imu, %zu gps, %zu frames%s\n", a.dir.c_str(), log->imu.size(), log->gps.size(),
               log->frames.size(), log->has_groundtruth ? ", ground truth present" : "");
  hil::LogCameraSource cam(log);
  hil::LogImuSource imu(log);
  hil::LogGpsSource gps(log);
  // The calibration: --calib, else what the recording says, else the log's own sensor.yaml.
  std::string calib = !a.calib.empty() ? a.calib : log->calibration_source;
  if (calib.empty() && fs::exists(fs::path(a.dir) / "mav0/cam0/sensor.yaml")) calib = a.dir;
  hil::SessionOptions so;
  const EstimatorConfig config = replayConfig(a, *log, calib, so);
  if (log->world_origin) so.origin = log->world_origin;
  if (a.order != "auto" && a.order != "arrival" && a.order != "timestamp")
    throw std::invalid_argument("tamar replay: --order must be auto, arrival or timestamp");
  if (a.order == "arrival" && log->arrival.empty())
    throw std::invalid_argument("tamar replay: --order arrival: " + a.dir + " has no arrival.csv");
  if (a.order != "timestamp") so.replay_order = log->arrival;
  const auto odometry = makeEstimator(a.estimator, config);
  const auto r = hil::runReplay(log->frames.empty() ? nullptr : &cam, log->imu.empty() ? nullptr : &imu,
                                log->gps.empty() ? nullptr : &gps, *odometry, nullptr, so);
  for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  auto j = sessionSummary(r);
  j["log"] = a.dir;
  j["estimator"] = a.estimator;
  j["order"] = so.replay_order.empty() ? "timestamp" : "arrival";
  j["replayed_in_recorded_order"] = r.replayed_in_recorded_order;
  if (!calib.empty()) j["calibration"] = calib;
  if (!a.out.empty()) {
    fs::create_directories(a.out);
    eval::writeTum(eval::cameraTrajectory(a.estimator, r.poses), fs::path(a.out) / "trajectory.tum");
    std::ofstream(fs::path(a.out) / "metrics.json") << j.dump(2) << '\n';
  }
  std::printf("%s\n", j.dump(2).c_str());
  return 0;
}

}  // namespace

Command replayCommand() {
  auto a = std::make_shared<ReplayArgs>();
  Command c;
  c.add = [a](CLI::App& app) {
    auto* sub = app.add_subcommand("replay", "Run the estimator on a recorded log (ours or a EuRoC folder)");
    sub->add_option("dir", a->dir, "Log folder (holding mav0/)")->required()->check(CLI::ExistingDirectory);
    sub->add_option("--out", a->out, "Write trajectory.tum and metrics.json here")->check(nonEmpty());
    sub->add_option("--calib", a->calib,
                    "sim:SCENARIO or a EuRoC folder (default: what the recording says, else DIR's own sensor.yaml)");
    sub->add_option("--estimator", a->estimator, "Which estimator to run (as tamar run --estimators)")
        ->capture_default_str();
    sub->add_option("--order", a->order, "auto (arrival.csv when present), arrival, or timestamp")->capture_default_str();
    return sub;
  };
  c.run = [a]() { return runReplay(*a); };
  return c;
}

}  // namespace tamar::tools
