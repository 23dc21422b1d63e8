// `tamar hil --camera SRC --imu SRC --gps SRC --out DIR`: runs the estimator live on any mix of
// real, emitted and simulated sensors, records every stream (raw bytes too, and the order the
// estimator got the messages in) and prints a status line.
//
// `sim:SCENARIO` sources are the simulator in process, paced in real time (frames rendered before
// the start); `--calib sim:SCENARIO` gives the estimator the very options `tamar run` uses for
// that scenario and its world origin, so the trajectory is comparable with `tamar run`'s.
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <yaml-cpp/yaml.h>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "estimator_config.hpp"
#include "scenario_setup.hpp"
#include "tamar/estimator/dead_reckoning.hpp"
#include "tamar/estimator/visual_odometry.hpp"
#include "tamar/hil/gps_sources.hpp"
#include "tamar/hil/paced_sources.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/hil/session.hpp"
#include "tamar/hil/siimu02_driver.hpp"
#include "tamar/hil/source_spec.hpp"

namespace tamar::tools {

VoOptions voOptionsForLog(const std::filesystem::path& dir);
nlohmann::json sessionSummary(const hil::SessionResult& r);

namespace {

/// The live estimator with the dead-reckoning baseline beside it: both get every message, the
/// session sees the primary's poses; the baseline's are kept for its own trajectory.
class WithDeadReckoning : public Odometry {
 public:
  WithDeadReckoning(Odometry& primary, DeadReckoningOptions o) : primary_(primary), dr_(std::move(o)) {}
  std::string name() const override { return primary_.name(); }
  void addImu(const ImuSample& s) override {
    primary_.addImu(s);
    dr_.addImu(s);
  }
  void addGps(const GpsFix& f, const Eigen::Vector3d& p) override {
    primary_.addGps(f, p);
    dr_.addGps(f, p);
  }
  PoseEstimate addFrame(const CameraFrame& frame) override {
    dr_poses_.push_back(dr_.addFrame(frame));
    return primary_.addFrame(frame);
  }
  const std::vector<PoseEstimate>& deadReckoningPoses() const { return dr_poses_; }

 private:
  Odometry& primary_;
  DeadReckoning dr_;
  std::vector<PoseEstimate> dr_poses_;
};

std::atomic<bool> g_stop{false};
extern "C" void onSigint(int) { g_stop = true; }

struct HilArgs {
  std::string camera, imu, gps, out, calib, aravis_interfaces = "USB3Vision", camera_trigger;
  double duration_s = 0, camera_rate_hz = 15.0, sim_start_delay_s = 1.0, gps_latency_ms = -1.0;
  int idle_ms = 5000;
  bool quiet = false;
  std::int64_t seed = -1;
  std::vector<std::string> overrides;
};

std::optional<std::uint64_t> seedOf(const HilArgs& a) {
  if (a.seed < 0) return std::nullopt;
  return static_cast<std::uint64_t>(a.seed);
}

/// The one scenario every sim: source of the session names ("" when none).
std::string simScenario(const HilArgs& a) {
  std::string name;
  for (const auto* spec : {&a.camera, &a.imu, &a.gps}) {
    if (spec->empty()) continue;
    const auto s = hil::parseSourceSpec(*spec, "sensor");
    if (s.kind != "sim") continue;
    if (!name.empty() && name != s.arg)
      throw std::invalid_argument("tamar hil: sim: sources must name the same scenario ('" + name + "' vs '" + s.arg + "')");
    name = s.arg;
  }
  return name;
}

int runHil(const HilArgs& a) {
  if (a.camera.empty() && a.imu.empty() && a.gps.empty())
    throw std::invalid_argument("tamar hil: give at least one of --camera, --imu, --gps");
  hil::Recorder rec(a.out);
  // Calibration: the estimator's options and the world origin.
  std::optional<ScenarioCalibration> cal;
  VoOptions vo_options;
  const std::string sim_name = simScenario(a);
  std::string calib = a.calib;
  if (calib.empty() && !sim_name.empty()) calib = "sim:" + sim_name;  // simulated sensors: their own calibration
  if (calib.rfind("sim:", 0) == 0) {
    const sim::Scenario sc = loadScenarioFor(calib.substr(4), a.overrides, seedOf(a));
    cal = calibrationFor(sc);
    vo_options = cal->paper;
    rec.writeCalibration(cal->camera, cal->camera_rate_hz, cal->T_body_cam, cal->T_body_imu, cal->imu_noise);
    std::vector<std::string> all = a.overrides;
    all.push_back("seed=" + std::to_string(sc.seed));
    rec.setCalibrationSource(calib, all);
    rec.writeEstimatorOptions(YAML::Dump(sc.estimator));
  } else if (!calib.empty()) {
    vo_options = voOptionsForLog(calib);
    rec.copyCalibration(calib);
    rec.setCalibrationSource(calib);
  }
  hil::SourceFactoryOptions fo;
  fo.aravis_interfaces = a.aravis_interfaces;
  fo.camera_width_px = vo_options.camera.width_px;
  fo.camera_height_px = vo_options.camera.height_px;
  fo.camera_frame_rate_hz = a.camera_rate_hz;
  fo.camera_trigger_source = a.camera_trigger;
  std::unique_ptr<hil::CameraSource> cam;
  std::unique_ptr<hil::ImuSource> imu;
  std::unique_ptr<hil::GpsSource> gps;
  // Simulated sensors: simulate (and render) everything first, then serve from T0 on.
  if (!sim_name.empty()) {
    const bool sim_camera = !a.camera.empty() && hil::parseSourceSpec(a.camera, "camera").kind == "sim";
    const sim::Scenario sc = loadScenarioFor(sim_name, a.overrides, seedOf(a));
    std::fprintf(stderr, "hil: simulating %s (seed %llu, %.1f s)%s\n", sc.name.c_str(),
                 static_cast<unsigned long long>(sc.seed), sc.duration_s, sim_camera ? ", rendering every frame" : "");
    auto sensors = simulateSensors(sc, sim_camera, [](std::size_t done, std::size_t total) {
      if (done % 20 == 0 || done == total) std::fprintf(stderr, "\rrendered %zu/%zu frames", done, total);
    });
    if (sim_camera) std::fprintf(stderr, "\n");
    const TimeNs t0 = hil::monotonicNowNs() + secondsToNs(a.sim_start_delay_s);
    const std::string what = "sim:" + sim_name + " (in process, paced)";
    if (!a.imu.empty() && hil::parseSourceSpec(a.imu, "imu").kind == "sim") {
      std::vector<hil::Timed<ImuSample>> items;
      for (const auto& e : sensors.imu) items.push_back({e.sample.t_ns, e.sample});
      imu = std::make_unique<hil::PacedImuSource>(what, std::move(items), t0);
    }
    if (!a.gps.empty() && hil::parseSourceSpec(a.gps, "gps").kind == "sim") {
      std::vector<hil::Timed<GpsFix>> items;
      for (const auto& e : sensors.gps) items.push_back({e.t_arrival_ns, e.measurement.fix});
      gps = std::make_unique<hil::PacedGpsSource>(what, std::move(items), t0);
    }
    if (sim_camera) {
      std::vector<hil::Timed<CameraFrame>> items;
      for (auto& f : sensors.frames) items.push_back({f.t_ns, std::move(f)});
      cam = std::make_unique<hil::PacedCameraSource>(what, std::move(items), t0);
    }
  }
  if (!cam && !a.camera.empty()) cam = hil::makeCameraSource(a.camera, fo);
  if (!imu && !a.imu.empty()) imu = hil::makeImuSource(a.imu, fo);
  if (!gps && !a.gps.empty()) gps = hil::makeGpsSource(a.gps, fo);
  // Raw streams are recorded as read, so they replay through the very same drivers.
  if (auto* s = dynamic_cast<hil::Siimu02SerialSource*>(imu.get()))
    s->setRawTap([&rec](const std::uint8_t* d, std::size_t n, TimeNs t) { rec.writeRawImu(d, n, t); });
  if (auto* s = dynamic_cast<hil::NmeaSerialSource*>(gps.get()))
    s->setRawTap([&rec](const std::uint8_t* d, std::size_t n, TimeNs t) { rec.writeRawNmea(d, n, t); });
  VisualOdometry vo(vo_options);
  hil::SessionOptions so;
  so.duration_s = a.duration_s;
  so.idle_timeout_ms = a.idle_ms;
  so.status_line = !a.quiet;
  if (cal) {
    so.origin = cal->origin;
    so.gps_latency_ms = cal->gps_latency_s * 1e3;
  }
  if (a.gps_latency_ms >= 0) so.gps_latency_ms = a.gps_latency_ms;
  std::signal(SIGINT, onSigint);
  std::signal(SIGTERM, onSigint);
  DeadReckoningOptions dr_options;
  dr_options.front_end = frontEndOptionsOf(vo_options);
  dr_options.hold_height = vo_options.height_sigma_m > 0.0;
  WithDeadReckoning both(vo, dr_options);
  const auto r = hil::runLive(cam.get(), imu.get(), gps.get(), both, &rec, so, &g_stop);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  hil::writeTum((std::filesystem::path(a.out) / "trajectory.tum").string(), r.poses);
  auto j = sessionSummary(r);
  {
    // The baseline, summarised like the estimator (its trajectory beside trajectory.tum).
    hil::SessionResult dr = r;
    dr.poses = both.deadReckoningPoses();
    hil::writeTum((std::filesystem::path(a.out) / "deadreckoning.tum").string(), dr.poses);
    const auto jd = sessionSummary(dr);
    j["deadreckoning"] = {{"status", jd["status"]}};
    if (jd.contains("vs_gps")) j["deadreckoning"]["vs_gps"] = jd["vs_gps"];
  }
  if (!calib.empty()) j["calibration"] = calib;
  std::ofstream(std::filesystem::path(a.out) / "metrics.json") << j.dump(2) << '\n';
  for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::printf("%s\n", j.dump(2).c_str());
  return 0;
}

}  // namespace

Command hilCommand() {
  auto a = std::make_shared<HilArgs>();
  Command c;
  c.add = [a](CLI::App& app) {
    auto* sub = app.add_subcommand("hil", "Run the estimator live on real, emitted or simulated sensors and record everything");
    sub->add_option("--camera", a->camera, "aravis:ID, log:DIR or sim:SCENARIO");
    sub->add_option("--imu", a->imu, "serial:/dev/ttyUSB0 (SiIMU02), file:RAW, log:DIR or sim:SCENARIO");
    sub->add_option("--gps", a->gps, "gpsd:127.0.0.1:2947, nmea:/dev/ttyACM0[@BAUD], file:NMEA, log:DIR or sim:SCENARIO");
    sub->add_option("--out", a->out, "Recording folder (EuRoC layout + gps0 + raw/ + arrival.csv)")->required()->check(nonEmpty());
    sub->add_option("--calib", a->calib,
                    "sim:SCENARIO (the options and world origin tamar run uses; the default with sim: sources) or a "
                    "EuRoC-style folder whose mav0/*/sensor.yaml give intrinsics and extrinsics");
    sub->add_option("--seed", a->seed, "sim: and --calib sim: the scenario's seed")
        ->check(CLI::NonNegativeNumber);
    sub->add_option("--set", a->overrides, "sim: and --calib sim: override a scenario key: dotted.key=value (repeatable)");
    sub->add_option("--duration", a->duration_s, "Stop after this many seconds (0 = until the sources end or Ctrl-C)")
        ->check(nonNegativeFinite());
    sub->add_option("--idle-ms", a->idle_ms, "A source silent this long is reported and stops")
        ->capture_default_str()
        ->check(CLI::Range(1, 3'600'000));
    sub->add_option("--aravis-interfaces", a->aravis_interfaces, "Aravis interfaces to enumerate (USB3Vision,GigEVision,Fake)")
        ->capture_default_str();
    sub->add_option("--camera-rate-hz", a->camera_rate_hz, "aravis: frame rate to set (0 = leave the camera's)")
        ->capture_default_str()
        ->check(nonNegativeFinite());
    sub->add_option("--camera-trigger", a->camera_trigger,
                    "aravis: trigger source (Line0 for a wired trigger; Software for tamar emit all's GigE camera, "
                    "which the emitter triggers); default free running");
    sub->add_option("--sim-start-delay", a->sim_start_delay_s, "sim: seconds between the end of rendering and T0")
        ->capture_default_str()
        ->check(nonNegativeFinite());
    sub->add_option("--gps-latency-ms", a->gps_latency_ms,
                    "The GPS receiver's epoch-to-output latency, to order fixes among frames (default: from "
                    "--calib sim:, else fixes go by arrival)")
        ->check(nonNegativeFinite());
    sub->add_flag("--quiet", a->quiet, "No live status line");
    return sub;
  };
  c.run = [a]() { return runHil(*a); };
  return c;
}

}  // namespace tamar::tools
