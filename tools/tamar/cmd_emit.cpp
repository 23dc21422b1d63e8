// `tamar emit imu|gps --from SRC [--to PATH | --pty]`: serves a recorded stream through the real
// interface in real time — SiIMU02 bytes paced at 250 Hz (with optional faults), NMEA for a gpsd.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <fcntl.h>
#include <filesystem>
#include <memory>
#include <variant>
#include <thread>

#include "commands.hpp"
#include "tamar/hil/emitters.hpp"
#include "tamar/hil/gps_sources.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/hil/serial_port.hpp"
#include "tamar/hil/source_spec.hpp"
#include "tamar/sim/scenario.hpp"
#include "tamar/sim/simulator.hpp"

namespace tamar::tools {
namespace {

std::atomic<bool> g_emit_stop{false};
extern "C" void onEmitSignal(int) { g_emit_stop = true; }

struct EmitArgs {
  std::string sensor, from, to;
  bool pty = false, gpsd = false;
  double rate_hz = 250.0, start_delay_s = 1.0;
  hil::Siimu02FaultOptions faults;
};

/// `sim:SCENARIO` (a built-in name or a YAML file): the simulator's own SiIMU02 messages (their
/// counts as the unit sends them) or its NMEA sentences at their arrival times. No rendering.
std::vector<hil::PacedChunk> simChunks(const std::string& scenario, const std::string& sensor, double rate_hz) {
  const std::filesystem::path path =
      std::filesystem::exists(scenario) ? std::filesystem::path(scenario) : sim::builtinScenarioPath(scenario);
  sim::Simulator simulator(sim::loadScenario(path));
  std::vector<sim::Siimu02Message> msgs;
  std::vector<hil::PacedChunk> chunks;
  TimeNs t0 = -1;
  while (auto e = simulator.next()) {
    if (sensor == "imu") {
      if (const auto* imu = std::get_if<sim::ImuEvent>(&*e)) msgs.push_back(imu->raw);
    } else if (const auto* gps = std::get_if<sim::GpsEvent>(&*e)) {
      if (t0 < 0) t0 = gps->t_arrival_ns;
      chunks.push_back({gps->t_arrival_ns - t0, std::vector<std::uint8_t>(gps->nmea.begin(), gps->nmea.end())});
    }
  }
  if (sensor == "imu") chunks = hil::siimu02Schedule(msgs, secondsToNs(1.0 / rate_hz), {});
  return chunks;
}

int runEmit(EmitArgs a) {
  std::vector<hil::PacedChunk> chunks;
  if (hil::parseSourceSpec(a.from, a.sensor).kind == "sim") {
    chunks = simChunks(hil::parseSourceSpec(a.from, a.sensor).arg, a.sensor, a.rate_hz);
    std::fprintf(stderr, "emit %s: %zu writes from the simulator\n", a.sensor.c_str(), chunks.size());
  } else if (a.sensor == "imu") {
    std::vector<ImuSample> samples;
    auto src = hil::makeImuSource(a.from);
    ImuSample s;
    while (src->next(s, 1000) == hil::ReadStatus::kOk) samples.push_back(s);
    chunks = hil::siimu02Schedule(hil::siimu02Messages(samples, 0), secondsToNs(1.0 / a.rate_hz), a.faults);
    std::fprintf(stderr, "emit imu: %zu SiIMU02 messages at %.1f Hz\n", samples.size(), a.rate_hz);
  } else {
    const auto spec = hil::parseSourceSpec(a.from, "gps");
    if (spec.kind == "file") {
      chunks = hil::nmeaLogSchedule(spec.arg, secondsToNs(1.0 / a.rate_hz));
    } else {
      auto src = hil::makeGpsSource(a.from);
      std::vector<GpsFix> fixes;
      GpsFix f;
      while (src->next(f, 1000) == hil::ReadStatus::kOk) fixes.push_back(f);
      chunks = hil::nmeaSchedule(fixes);
    }
    std::fprintf(stderr, "emit gps: %zu NMEA writes\n", chunks.size());
  }
  std::unique_ptr<hil::PtyPair> pty;
  std::unique_ptr<hil::SerialPort> port;
  std::unique_ptr<hil::GpsdProcess> gpsd;
  int fd = -1;
  if (a.pty || a.to.empty()) {
    hil::SerialOptions so;
    if (a.sensor == "gps") so = hil::SerialOptions{.baud = 9600, .stop_bits = 1, .low_latency = false};
    pty = std::make_unique<hil::PtyPair>(so);
    fd = pty->masterFd();
    std::printf("pty %s\n", pty->slavePath().c_str());
    if (a.gpsd) {
      gpsd = std::make_unique<hil::GpsdProcess>(pty->slavePath());
      std::printf("gpsd 127.0.0.1:%s\n", gpsd->port().c_str());
    }
  } else {
    hil::SerialOptions so;
    if (a.sensor == "gps") so = hil::SerialOptions{.baud = 9600, .stop_bits = 1};
    port = std::make_unique<hil::SerialPort>(a.to, so);
    fd = port->fd();
  }
  std::fflush(stdout);
  hil::PacedWriter w;
  // SIGINT/SIGTERM end the emission cleanly, so the private gpsd is stopped by its destructor.
  std::signal(SIGINT, onEmitSignal);
  std::signal(SIGTERM, onEmitSignal);
  w.start(fd, std::move(chunks), hil::monotonicNowNs() + secondsToNs(a.start_delay_s));
  while (!w.finished() && !g_emit_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  w.stop();
  w.join();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  std::fprintf(stderr, "emit: wrote %llu bytes, %llu chunks late, %llu bytes not accepted\n",
               static_cast<unsigned long long>(w.bytesWritten()), static_cast<unsigned long long>(w.chunksLate()),
               static_cast<unsigned long long>(w.bytesUnwritten()));
  return w.bytesUnwritten() == 0 ? 0 : 2;
}

}  // namespace

Command emitCommand() {
  auto a = std::make_shared<EmitArgs>();
  Command c;
  c.add = [a](CLI::App& app) {
    auto* sub = app.add_subcommand("emit", "Serve a recorded IMU or GPS stream through a serial port or pty in real time");
    sub->add_option("sensor", a->sensor, "imu or gps")->required()->check(CLI::IsMember({"imu", "gps"}));
    sub->add_option("--from", a->from, "sim:SCENARIO; imu: log:DIR or file:RAW; gps: file:NMEA or log:DIR")->required();
    sub->add_option("--to", a->to, "Serial port to write (else a new pty, printed on stdout)");
    sub->add_flag("--pty", a->pty, "Write to a new pseudo-terminal");
    sub->add_flag("--gpsd", a->gpsd, "gps: start a private gpsd on the pty (port printed on stdout)");
    sub->add_option("--rate-hz", a->rate_hz, "imu: message rate; gps file: lines per second")->capture_default_str();
    sub->add_option("--start-delay", a->start_delay_s, "Seconds before the first write")->capture_default_str();
    sub->add_option("--garbage", a->faults.garbage_probability, "imu: probability of garbage before a message");
    sub->add_option("--corrupt", a->faults.corrupt_probability, "imu: probability of a corrupted message");
    sub->add_option("--drop", a->faults.drop_probability, "imu: probability of a dropped message");
    sub->add_option("--split", a->faults.split_probability, "imu: probability of a split write");
    sub->add_option("--seed", a->faults.seed, "Fault seed")->capture_default_str();
    return sub;
  };
  c.run = [a]() { return runEmit(*a); };
  return c;
}

}  // namespace tamar::tools
