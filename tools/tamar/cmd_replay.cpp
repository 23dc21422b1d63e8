// `tamar replay DIR [--out DIR]`: runs the estimator on a recorded log (ours or a EuRoC folder),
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
#include "scenario_setup.hpp"
#include "tamar/estimator/visual_odometry.hpp"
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

/// The estimator's options for a EuRoC folder: cam0 intrinsics, distortion and R_cam_imu from
/// the T_BS of cam0 and imu0 (body = imu in EuRoC). Missing files keep the defaults.
VoOptions voOptionsForLog(const fs::path& dir) {
  VoOptions o;
  const fs::path cam = dir / "mav0/cam0/sensor.yaml";
  const auto res = eurocYamlList(cam, "resolution");
  const auto k = eurocYamlList(cam, "intrinsics");
  const auto d = eurocYamlList(cam, "distortion_coefficients");
  const auto t_bs = eurocYamlList(cam, "  data");
  if (res.size() == 2 && k.size() == 4) {
    o.camera.width_px = static_cast<int>(res[0]);
    o.camera.height_px = static_cast<int>(res[1]);
    o.camera.fx_px = k[0];
    o.camera.fy_px = k[1];
    o.camera.cx_px = k[2];
    o.camera.cy_px = k[3];
    if (d.size() >= 4) {
      o.camera.k1 = d[0];
      o.camera.k2 = d[1];
      o.camera.p1 = d[2];
      o.camera.p2 = d[3];
    }
  }
  const auto imu_bs = eurocYamlList(dir / "mav0/imu0/sensor.yaml", "  data");
  Eigen::Matrix3d R_body_cam = Eigen::Matrix3d::Identity(), R_body_imu = Eigen::Matrix3d::Identity();
  if (t_bs.size() == 16)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R_body_cam(r, c) = t_bs[static_cast<std::size_t>(4 * r + c)];
  if (imu_bs.size() == 16)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R_body_imu(r, c) = imu_bs[static_cast<std::size_t>(4 * r + c)];
  // docs/conventions.md: R_cam_imu = R_body_cam^T R_body_imu.
  o.orientation.R_cam_imu = R_body_cam.transpose() * R_body_imu;
  o.R_body_imu = R_body_imu;  // EuRoC: body = imu (identity, the default)
  return o;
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
  std::string dir, out, calib, order = "auto";
};

int runReplay(const ReplayArgs& a) {
  auto log = std::make_shared<const hil::EurocLog>(hil::loadEurocLog(a.dir));
  std::fprintf(stderr, "replay %s: %zu imu, %zu gps, %zu frames%s\n", a.dir.c_str(), log->imu.size(), log->gps.size(),
               log->frames.size(), log->has_groundtruth ? ", ground truth present" : "");
  hil::LogCameraSource cam(log);
  hil::LogImuSource imu(log);
  hil::LogGpsSource gps(log);
  // The live run's calibration: rebuilt from its scenario when it came from one, else the yaml.
  const std::string calib = !a.calib.empty() ? a.calib : log->calibration_source;
  VoOptions vo_options;
  hil::SessionOptions so;
  if (calib.rfind("sim:", 0) == 0) {
    // The recording's overrides (and seed) belong to its own calibration source only.
    const auto overrides = calib == log->calibration_source ? log->calibration_overrides : std::vector<std::string>{};
    const auto cal = calibrationFor(loadScenarioFor(calib.substr(4), overrides, std::nullopt));
    vo_options = cal.paper;
    so.origin = cal.origin;
  } else {
    vo_options = voOptionsForLog(calib.empty() ? a.dir : calib);
  }
  if (log->world_origin) so.origin = log->world_origin;
  if (a.order != "auto" && a.order != "arrival" && a.order != "timestamp")
    throw std::invalid_argument("tamar replay: --order must be auto, arrival or timestamp");
  if (a.order == "arrival" && log->arrival.empty())
    throw std::invalid_argument("tamar replay: --order arrival: " + a.dir + " has no arrival.csv");
  if (a.order != "timestamp") so.replay_order = log->arrival;
  VisualOdometry vo(vo_options);
  const auto r = hil::runReplay(log->frames.empty() ? nullptr : &cam, log->imu.empty() ? nullptr : &imu,
                                log->gps.empty() ? nullptr : &gps, vo, nullptr, so);
  for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  auto j = sessionSummary(r);
  j["log"] = a.dir;
  j["order"] = so.replay_order.empty() ? "timestamp" : "arrival";
  j["replayed_in_recorded_order"] = r.replayed_in_recorded_order;
  if (!calib.empty()) j["calibration"] = calib;
  if (!a.out.empty()) {
    fs::create_directories(a.out);
    hil::writeTum((fs::path(a.out) / "trajectory.tum").string(), r.poses);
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
    sub->add_option("--calib", a->calib, "sim:SCENARIO or a EuRoC folder (default: what the recording says, else DIR)");
    sub->add_option("--order", a->order, "auto (arrival.csv when present), arrival, or timestamp")->capture_default_str();
    return sub;
  };
  c.run = [a]() { return runReplay(*a); };
  return c;
}

}  // namespace tamar::tools
