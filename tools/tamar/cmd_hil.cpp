// `tamar hil --camera SRC --imu SRC --gps SRC --out DIR`: runs the estimator live on any mix of
// real and emitted sensors, records every stream (raw bytes too) and prints a status line.
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "tamar/estimator/visual_odometry.hpp"
#include "tamar/hil/gps_sources.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/hil/session.hpp"
#include "tamar/hil/siimu02_driver.hpp"
#include "tamar/hil/source_spec.hpp"

namespace tamar::tools {

VoOptions voOptionsForLog(const std::filesystem::path& dir);
nlohmann::json sessionSummary(const hil::SessionResult& r);

namespace {

std::atomic<bool> g_stop{false};
extern "C" void onSigint(int) { g_stop = true; }

struct HilArgs {
  std::string camera, imu, gps, out, calib, aravis_interfaces = "USB3Vision";
  double duration_s = 0;
  int idle_ms = 5000;
  bool quiet = false;
};

int runHil(const HilArgs& a) {
  if (a.camera.empty() && a.imu.empty() && a.gps.empty())
    throw std::invalid_argument("tamar hil: give at least one of --camera, --imu, --gps");
  hil::SourceFactoryOptions fo;
  fo.aravis_interfaces = a.aravis_interfaces;
  hil::Recorder rec(a.out);
  std::unique_ptr<hil::CameraSource> cam;
  std::unique_ptr<hil::ImuSource> imu;
  std::unique_ptr<hil::GpsSource> gps;
  if (!a.camera.empty()) cam = hil::makeCameraSource(a.camera, fo);
  if (!a.imu.empty()) imu = hil::makeImuSource(a.imu, fo);
  if (!a.gps.empty()) gps = hil::makeGpsSource(a.gps, fo);
  // Raw streams are recorded as read, so they replay through the very same drivers.
  if (auto* s = dynamic_cast<hil::Siimu02SerialSource*>(imu.get()))
    s->setRawTap([&rec](const std::uint8_t* d, std::size_t n, TimeNs t) { rec.writeRawImu(d, n, t); });
  if (auto* s = dynamic_cast<hil::NmeaSerialSource*>(gps.get()))
    s->setRawTap([&rec](const std::uint8_t* d, std::size_t n, TimeNs t) { rec.writeRawNmea(d, n, t); });
  VoOptions vo_options = a.calib.empty() ? VoOptions{} : voOptionsForLog(a.calib);
  VisualOdometry vo(vo_options);
  hil::SessionOptions so;
  so.duration_s = a.duration_s;
  so.idle_timeout_ms = a.idle_ms;
  so.status_line = !a.quiet;
  std::signal(SIGINT, onSigint);
  const auto r = hil::runLive(cam.get(), imu.get(), gps.get(), vo, &rec, so, &g_stop);
  std::signal(SIGINT, SIG_DFL);
  hil::writeTum((std::filesystem::path(a.out) / "trajectory.tum").string(), r.poses);
  auto j = sessionSummary(r);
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
    auto* sub = app.add_subcommand("hil", "Run the estimator live on real or emitted sensors and record everything");
    sub->add_option("--camera", a->camera, "aravis:ID or log:DIR");
    sub->add_option("--imu", a->imu, "serial:/dev/ttyUSB0 (SiIMU02), file:RAW or log:DIR");
    sub->add_option("--gps", a->gps, "gpsd:127.0.0.1:2947, nmea:/dev/ttyACM0[@BAUD], file:NMEA or log:DIR");
    sub->add_option("--out", a->out, "Recording folder (EuRoC layout + gps0 + raw/)")->required();
    sub->add_option("--calib", a->calib, "EuRoC-style folder whose mav0/*/sensor.yaml give intrinsics and extrinsics");
    sub->add_option("--duration", a->duration_s, "Stop after this many seconds (0 = until the sources end or Ctrl-C)");
    sub->add_option("--idle-ms", a->idle_ms, "A source silent this long is reported and stops")->capture_default_str();
    sub->add_option("--aravis-interfaces", a->aravis_interfaces, "Aravis interfaces to enumerate (USB3Vision,GigEVision,Fake)")
        ->capture_default_str();
    sub->add_flag("--quiet", a->quiet, "No live status line");
    return sub;
  };
  c.run = [a]() { return runHil(*a); };
  return c;
}

}  // namespace tamar::tools
