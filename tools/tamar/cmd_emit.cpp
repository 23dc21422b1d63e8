// `tamar emit imu|gps --from SRC [--to PATH | --pty]`: serves a recorded stream through the real
// interface in real time — SiIMU02 bytes paced at 250 Hz (with optional faults), NMEA for a gpsd.
// `tamar emit all --from sim:SCENARIO`: all three simulated sensors at once, from one start instant
// on the host clock: SiIMU02 bytes on a pty, NMEA on a pty read by a private gpsd, and the
// pre-rendered frames as a GigE Vision camera on loopback (docs/hil.md, "End-to-end bench").
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <fcntl.h>
#include <filesystem>
#include <memory>
#include <optional>
#include <variant>
#include <thread>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "scenario_setup.hpp"
#include "tamar/hil/aravis_camera.hpp"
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
  double rate_hz = 250.0, start_delay_s = -1.0, linger_s = 1.0;
  hil::Siimu02FaultOptions faults;
  std::int64_t seed = -1;  ///< imu: fault seed (default 1); sim: scenario seed
  std::vector<std::string> overrides;
  std::string camera_address = "127.0.0.1";
};

std::optional<std::uint64_t> scenarioSeed(const EmitArgs& a) {
  if (a.seed < 0) return std::nullopt;
  return static_cast<std::uint64_t>(a.seed);
}

/// `sim:SCENARIO` (a built-in name or a YAML file): the simulator's own SiIMU02 messages (their
/// counts as the unit sends them) or its NMEA sentences at their arrival times. No rendering.
std::vector<hil::PacedChunk> simChunks(const EmitArgs& a, const std::string& scenario, const std::string& sensor,
                                       double rate_hz) {
  sim::Simulator simulator(loadScenarioFor(scenario, a.overrides, scenarioSeed(a)));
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

/// `emit all`: every sensor of a simulated scenario through its real interface, one clock.
int runEmitAll(const EmitArgs& a) {
  const auto spec = hil::parseSourceSpec(a.from, "all");
  if (spec.kind != "sim") throw std::invalid_argument("tamar emit all: --from must be sim:SCENARIO");
  const sim::Scenario scenario = loadScenarioFor(spec.arg, a.overrides, scenarioSeed(a));
  std::fprintf(stderr, "emit all: %s seed %llu, %.1f s: simulating and rendering every frame first\n",
               scenario.name.c_str(), static_cast<unsigned long long>(scenario.seed), scenario.duration_s);
  const auto sensors = simulateSensors(scenario, true, [](std::size_t done, std::size_t total) {
    if (done % 20 == 0 || done == total) std::fprintf(stderr, "\rrendered %zu/%zu frames", done, total);
  });
  std::fprintf(stderr, "\nemit all: %zu imu, %zu gps, %zu frames (rendered in %.1f s)\n", sensors.imu.size(),
               sensors.gps.size(), sensors.frames.size(), sensors.render_s);
  // The interfaces, before the start instant is chosen.
  hil::PtyPair imu_pty;  // 460800 8N2, as the SiIMU02
  hil::PtyPair gps_pty(hil::SerialOptions{.baud = 9600, .stop_bits = 1, .low_latency = false});
  hil::GpsdProcess gpsd(gps_pty.slavePath());
  hil::GigeCameraEmitterOptions co;
  co.interface_address = a.camera_address;
  hil::GigeCameraEmitter camera(co);
  // One start instant T0 on CLOCK_MONOTONIC, at a whole second of UTC: simulation time t is
  // served at T0 + t, NMEA says UTC(T0) + t, the camera's device clock reads T0 + t.
  std::int64_t utc_t0 = 0;
  const TimeNs t0 = hil::wholeSecondStart(secondsToNs(a.start_delay_s < 0 ? 3.0 : a.start_delay_s), &utc_t0);
  std::vector<std::pair<TimeNs, sim::Siimu02Message>> imu_msgs;
  imu_msgs.reserve(sensors.imu.size());
  for (const auto& e : sensors.imu) imu_msgs.emplace_back(e.sample.t_ns, e.raw);
  std::vector<std::pair<TimeNs, GpsFix>> fixes;
  for (const auto& e : sensors.gps) fixes.emplace_back(e.t_arrival_ns, e.measurement.fix);
  sim::NmeaEncodeOptions nmea = sensors.nmea;
  nmea.utc_ns_at_t0 = utc_t0;
  std::vector<hil::PacedFrame> frames;
  frames.reserve(sensors.frames.size());
  for (const auto& f : sensors.frames) {
    hil::PacedFrame p{f.t_ns, f};
    p.frame.t_ns = t0 + f.t_ns;  // the device timestamp
    frames.push_back(std::move(p));
  }
  std::printf("imu serial:%s\n", imu_pty.slavePath().c_str());
  std::printf("gps gpsd:127.0.0.1:%s\n", gpsd.port().c_str());
  std::printf("camera aravis:%s\n", camera.deviceId().c_str());
  std::printf("camera_trigger Software\n");
  std::printf("t0_monotonic_ns %lld\n", static_cast<long long>(t0));
  std::printf("t0_utc_ns %lld\n", static_cast<long long>(utc_t0));
  std::printf("duration_s %.3f\n", scenario.duration_s);
  std::printf("ready\n");
  std::fflush(stdout);
  std::signal(SIGINT, onEmitSignal);
  std::signal(SIGTERM, onEmitSignal);
  hil::PacedWriter imu_w, gps_w;
  imu_w.start(imu_pty.masterFd(), hil::siimu02TimedSchedule(imu_msgs), t0);
  gps_w.start(gps_pty.masterFd(), hil::nmeaTimedSchedule(fixes, nmea), t0);
  camera.start(std::move(frames), t0);
  while (!g_emit_stop.load() && !(imu_w.finished() && gps_w.finished() && camera.finished()))
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  // Let the readers drain (gpsd forwards the last fix, the client pops the last frame).
  const TimeNs linger_end = hil::monotonicNowNs() + secondsToNs(a.linger_s);
  while (!g_emit_stop.load() && hil::monotonicNowNs() < linger_end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  imu_w.stop();
  gps_w.stop();
  camera.stop();
  imu_w.join();
  gps_w.join();
  camera.join();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  const auto cs = camera.stats();
  std::fprintf(stderr,
               "emit all: imu %llu bytes (%llu writes late > 2 ms, %llu bytes not accepted); gps %llu bytes (%llu late, "
               "%llu not accepted); camera %llu triggered, %llu sent (%llu late > 5 ms), %llu dropped (trigger not "
               "taken), %llu fills without a frame%s\n",
               static_cast<unsigned long long>(imu_w.bytesWritten()), static_cast<unsigned long long>(imu_w.chunksLate()),
               static_cast<unsigned long long>(imu_w.bytesUnwritten()), static_cast<unsigned long long>(gps_w.bytesWritten()),
               static_cast<unsigned long long>(gps_w.chunksLate()), static_cast<unsigned long long>(gps_w.bytesUnwritten()),
               static_cast<unsigned long long>(cs.triggered), static_cast<unsigned long long>(cs.served),
               static_cast<unsigned long long>(cs.late), static_cast<unsigned long long>(cs.not_taken),
               static_cast<unsigned long long>(cs.underruns), g_emit_stop.load() ? " (stopped by signal)" : "");
  const bool complete = imu_w.bytesUnwritten() == 0 && gps_w.bytesUnwritten() == 0 && cs.not_taken == 0 &&
                        cs.underruns == 0 && cs.served == sensors.frames.size();
  return complete ? 0 : 2;
}

int runEmit(EmitArgs a) {
  a.faults.validate();
  if (a.sensor == "all") return runEmitAll(a);
  if (a.seed >= 0 && hil::parseSourceSpec(a.from, a.sensor).kind != "sim") a.faults.seed = static_cast<std::uint64_t>(a.seed);
  if (a.start_delay_s < 0) a.start_delay_s = 1.0;
  std::vector<hil::PacedChunk> chunks;
  if (hil::parseSourceSpec(a.from, a.sensor).kind == "sim") {
    chunks = simChunks(a, hil::parseSourceSpec(a.from, a.sensor).arg, a.sensor, a.rate_hz);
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
    auto* sub = app.add_subcommand(
        "emit", "Serve a recorded or simulated stream through its real interface in real time (all: every sensor)");
    sub->add_option("sensor", a->sensor, "imu, gps, or all (sim:SCENARIO only: pty + gpsd + GigE camera)")
        ->required()
        ->check(CLI::IsMember({"imu", "gps", "all"}));
    sub->add_option("--from", a->from, "sim:SCENARIO; imu: log:DIR or file:RAW; gps: file:NMEA or log:DIR")->required();
    sub->add_option("--set", a->overrides, "sim: override a scenario key: dotted.key=value (repeatable)");
    sub->add_option("--camera-address", a->camera_address, "all: local address the GigE camera listens on")
        ->capture_default_str();
    sub->add_option("--linger", a->linger_s, "all: seconds to keep the interfaces open after the last message")
        ->capture_default_str()
        ->check(nonNegativeFinite());
    sub->add_option("--to", a->to, "Serial port to write (else a new pty, printed on stdout)");
    sub->add_flag("--pty", a->pty, "Write to a new pseudo-terminal");
    sub->add_flag("--gpsd", a->gpsd, "gps: start a private gpsd on the pty (port printed on stdout)");
    sub->add_option("--rate-hz", a->rate_hz, "imu: message rate; gps file: lines per second")
        ->capture_default_str()
        ->check(positiveFinite());
    sub->add_option("--start-delay", a->start_delay_s, "Seconds before the first write (default 1; all: 3, to a whole UTC second)")
        ->check(nonNegativeFinite());
    sub->add_option("--garbage", a->faults.garbage_probability, "imu: probability of garbage before a message")->check(probability());
    sub->add_option("--corrupt", a->faults.corrupt_probability, "imu: probability of a corrupted message")->check(probability());
    sub->add_option("--drop", a->faults.drop_probability, "imu: probability of a dropped message")->check(probability());
    sub->add_option("--split", a->faults.split_probability, "imu: probability of a split write")->check(probability());
    sub->add_option("--seed", a->seed, "sim: the scenario's seed; otherwise the fault seed (default 1)")
        ->check(CLI::NonNegativeNumber);
    return sub;
  };
  c.run = [a]() { return runEmit(*a); };
  return c;
}

}  // namespace tamar::tools
