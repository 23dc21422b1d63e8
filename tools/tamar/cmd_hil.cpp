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
#include "estimator_registry.hpp"
#include "tamar/eval/io.hpp"
#include "tamar/hil/gps_sources.hpp"
#include "tamar/hil/paced_sources.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/hil/session.hpp"
#include "tamar/hil/siimu02_driver.hpp"
#include "tamar/hil/source_spec.hpp"

namespace tamar::tools {

nlohmann::json sessionSummary(const hil::SessionResult& r);

namespace {

std::atomic<bool> g_stop{false};
extern "C" void onSigint(int) { g_stop = true; }

struct HilArgs {
  std::string camera, imu, gps, out, calib, aravis_interfaces = "USB3Vision", camera_trigger;
  double duration_s = 0, camera_rate_hz = 15.0, sim_start_delay_s = 1.0, gps_latency_ms = -1.0;
  int idle_ms = 5000;
  bool quiet = false;
  std::string seed;  ///< checked text (seedFrom); empty: the scenario's
  std::vector<std::string> overrides;
};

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

/// The estimators' options and the world origin of a session, recorded with it.
struct HilCalibration {
  std::string source;                     ///< sim:SCENARIO, a folder, or "" (none)
  std::optional<ScenarioCalibration> sim;  ///< with a sim: calibration
  EstimatorConfig config;
};

/// --calib (default: the sim: sources' scenario) into the estimators' options, written to the
/// recording so that it replays with them.
HilCalibration calibrate(const HilArgs& a, const std::string& sim_name, hil::Recorder& rec) {
  HilCalibration c;
  c.source = a.calib;
  if (c.source.empty() && !sim_name.empty()) c.source = "sim:" + sim_name;  // simulated sensors: their own calibration
  if (c.source.rfind("sim:", 0) == 0) {
    const sim::Scenario sc = loadScenarioFor(c.source.substr(4), a.overrides, seedFrom(a.seed));
    const ScenarioCalibration& cal = c.sim.emplace(calibrationFor(sc));
    c.config = cal.estimators;
    rec.writeCalibration(cal.camera, cal.camera_rate_hz, cal.T_body_cam, cal.T_body_imu, cal.imu_noise);
    std::vector<std::string> all = a.overrides;
    all.push_back("seed=" + std::to_string(sc.seed));
    rec.setCalibrationSource(c.source, all);
    rec.writeEstimatorOptions(YAML::Dump(sc.estimator));
  } else if (!c.source.empty()) {
    c.config = estimatorConfigForDataset(c.source, c.source);
    rec.copyCalibration(c.source);
    rec.setCalibrationSource(c.source);
  } else {
    sharePaperFrontEnd(c.config);  // no calibration: every estimator's defaults, one front end
  }
  return c;
}

struct HilSources {
  std::unique_ptr<hil::CameraSource> camera;
  std::unique_ptr<hil::ImuSource> imu;
  std::unique_ptr<hil::GpsSource> gps;
};

/// Simulated sensors: simulate (and render) everything first, then serve from T0 on.
void openSimSources(const HilArgs& a, const std::string& sim_name, HilSources& s) {
  const bool sim_camera = !a.camera.empty() && hil::parseSourceSpec(a.camera, "camera").kind == "sim";
  const sim::Scenario sc = loadScenarioFor(sim_name, a.overrides, seedFrom(a.seed));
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
    s.imu = std::make_unique<hil::PacedImuSource>(what, std::move(items), t0);
  }
  if (!a.gps.empty() && hil::parseSourceSpec(a.gps, "gps").kind == "sim") {
    std::vector<hil::Timed<GpsFix>> items;
    for (const auto& e : sensors.gps) items.push_back({e.t_arrival_ns, e.measurement.fix});
    s.gps = std::make_unique<hil::PacedGpsSource>(what, std::move(items), t0);
  }
  if (sim_camera) {
    std::vector<hil::Timed<CameraFrame>> items;
    for (auto& f : sensors.frames) items.push_back({f.t_ns, std::move(f)});
    s.camera = std::make_unique<hil::PacedCameraSource>(what, std::move(items), t0);
  }
}

/// Every source the arguments name; raw streams are recorded as read, so they replay through
/// the very same drivers.
HilSources openSources(const HilArgs& a, const std::string& sim_name, const PinholeRadtan& camera, hil::Recorder& rec) {
  hil::SourceFactoryOptions fo;
  fo.aravis_interfaces = a.aravis_interfaces;
  fo.camera_width_px = camera.width_px;
  fo.camera_height_px = camera.height_px;
  fo.camera_frame_rate_hz = a.camera_rate_hz;
  fo.camera_trigger_source = a.camera_trigger;
  HilSources s;
  if (!sim_name.empty()) openSimSources(a, sim_name, s);
  if (!s.camera && !a.camera.empty()) s.camera = hil::makeCameraSource(a.camera, fo);
  if (!s.imu && !a.imu.empty()) s.imu = hil::makeImuSource(a.imu, fo);
  if (!s.gps && !a.gps.empty()) s.gps = hil::makeGpsSource(a.gps, fo);
  if (auto* d = dynamic_cast<hil::Siimu02SerialSource*>(s.imu.get()))
    d->setRawTap([&rec](const std::uint8_t* data, std::size_t n, TimeNs t) { rec.writeRawImu(data, n, t); });
  if (auto* d = dynamic_cast<hil::NmeaSerialSource*>(s.gps.get()))
    d->setRawTap([&rec](const std::uint8_t* data, std::size_t n, TimeNs t) { rec.writeRawNmea(data, n, t); });
  return s;
}

hil::SessionOptions sessionOptionsOf(const HilArgs& a, const HilCalibration& cal) {
  hil::SessionOptions so;
  so.duration_s = a.duration_s;
  so.idle_timeout_ms = a.idle_ms;
  so.status_line = !a.quiet;
  if (cal.sim) {
    so.origin = cal.sim->origin;
    so.gps_latency_ms = cal.sim->gps_latency_s * 1e3;
  }
  if (a.gps_latency_ms >= 0) so.gps_latency_ms = a.gps_latency_ms;
  return so;
}

/// trajectory.tum (ours), deadreckoning.tum (the baseline) and metrics.json in the recording.
void writeHilResults(const HilArgs& a, const HilCalibration& cal, const hil::SessionResult& r) {
  const std::filesystem::path out(a.out);
  eval::writeTum(eval::cameraTrajectory("paper", r.poses), out / "trajectory.tum");
  auto j = sessionSummary(r);
  {
    // The baseline, summarised like the estimator (its trajectory beside trajectory.tum).
    hil::SessionResult dr = r;
    dr.poses = r.estimators.at(1).poses;
    eval::writeTum(eval::cameraTrajectory(baselineEstimator(), dr.poses), out / (baselineEstimator() + ".tum"));
    const auto jd = sessionSummary(dr);
    j[baselineEstimator()] = {{"status", jd["status"]}};
    if (jd.contains("vs_gps")) j[baselineEstimator()]["vs_gps"] = jd["vs_gps"];
  }
  if (!cal.source.empty()) j["calibration"] = cal.source;
  std::ofstream(out / "metrics.json") << j.dump(2) << '\n';
  for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::printf("%s\n", j.dump(2).c_str());
}

int runHil(const HilArgs& a) {
  if (a.camera.empty() && a.imu.empty() && a.gps.empty())
    throw std::invalid_argument("tamar hil: give at least one of --camera, --imu, --gps");
  hil::Recorder rec(a.out);
  const std::string sim_name = simScenario(a);
  const HilCalibration cal = calibrate(a, sim_name, rec);
  HilSources src = openSources(a, sim_name, cal.config.paper.camera, rec);
  // Ours, with the dead-reckoning baseline beside it: both get every message.
  const auto ours = makeEstimator("paper", cal.config);
  const auto baseline = makeEstimator(baselineEstimator(), cal.config);
  const hil::SessionOptions so = sessionOptionsOf(a, cal);
  std::signal(SIGINT, onSigint);
  std::signal(SIGTERM, onSigint);
  const auto r = hil::runLive(src.camera.get(), src.imu.get(), src.gps.get(), {ours.get(), baseline.get()}, &rec, so,
                              &g_stop);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  writeHilResults(a, cal, r);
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
    sub->add_option("--seed", a->seed, "sim: and --calib sim: the scenario's seed")->check(seedNumber());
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
