// `tamar emit imu|gps --from SRC [--to PATH | --pty]`: serves a recorded stream through the real
// interface in real time — SiIMU02 bytes paced at 250 Hz (with optional faults), NMEA for a gpsd.
// `tamar emit all --from sim:SCENARIO`: all three simulated sensors at once, from one start instant
// on the host clock: SiIMU02 bytes on a pty, NMEA on a pty read by a private gpsd, and the
// frames, rendered ahead in a bounded ring, as a GigE Vision camera on loopback (docs/hil.md,
// "End-to-end bench").
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <csignal>
#include <cstdio>
#include <fcntl.h>
#include <filesystem>
#include <memory>
#include <optional>
#include <variant>
#include <thread>

#include <nlohmann/json.hpp>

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
  std::string seed;  ///< checked text (seedFrom); imu: fault seed (default 1); sim: scenario seed
  std::vector<std::string> overrides;
  std::string camera_address = "127.0.0.1";
  std::size_t ring_frames = hil::RenderAheadOptions{}.ring_frames;
  double preroll_s = 20.0;
  std::string summary;
};

/// `sim:SCENARIO` (a built-in name or a YAML file): the simulator's own SiIMU02 messages (their
/// counts as the unit sends them) or its NMEA sentences at their arrival times. No rendering.
std::vector<hil::PacedChunk> simChunks(const EmitArgs& a, const std::string& scenario, const std::string& sensor,
                                       double rate_hz) {
  sim::Simulator simulator(loadScenarioFor(scenario, a.overrides, seedFrom(a.seed)));
  std::vector<wire::Siimu02Message> msgs;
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

/// The render-ahead ring's options: the camera emitter's lead and lateness.
hil::RenderAheadOptions renderAheadOptionsOf(const EmitArgs& a, const hil::GigeCameraEmitterOptions& co) {
  hil::RenderAheadOptions ro;
  ro.ring_frames = a.ring_frames;
  ro.lead_ms = co.lead_ms;
  ro.first_lead_ms = co.first_lead_ms;
  ro.max_lag_ms = co.max_late_ms;
  ro.validate();
  return ro;
}

/// Pre-roll: the render thread fills the ring (or renders the whole route, if shorter; at most
/// --preroll seconds) before the clock starts; it then keeps the ring full while the camera
/// drains it.
void preroll(const EmitArgs& a, hil::RenderAhead& render, std::size_t expected) {
  const auto ring = render.ring();
  const TimeNs preroll_end = hil::monotonicNowNs() + secondsToNs(a.preroll_s);
  while (!g_emit_stop.load() && ring->size() < ring->capacity() && !ring->finished() &&
         hil::monotonicNowNs() < preroll_end) {
    ring->waitFullOrFinished(std::min(preroll_end, hil::monotonicNowNs() + 2 * kNsPerSecond));
    std::fprintf(stderr, "\rpre-roll: rendered %zu/%zu frames", static_cast<std::size_t>(ring->pushed()),
                 std::min(expected, ring->capacity()));
  }
}

/// The sensors' interfaces and writers of `emit all`, and its start instant.
struct EmitAllBench {
  hil::PtyPair imu_pty;  // 460800 8N2, as the SiIMU02
  hil::PtyPair gps_pty{hil::SerialOptions{.baud = 9600, .stop_bits = 1, .low_latency = false}};
  hil::GpsdProcess gpsd{gps_pty.slavePath()};
  hil::GigeCameraEmitter camera;
  hil::PacedWriter imu_w, gps_w;
  TimeNs t0 = 0;
  std::int64_t utc_t0 = 0;
  double end_lag_s = 0.0;  ///< how long after the scenario's end the streams finished
  explicit EmitAllBench(const hil::GigeCameraEmitterOptions& co) : camera(co) {}
};

/// Tells the client where every sensor is and when T0 is ("ready" last).
void announce(const EmitAllBench& b, const sim::Scenario& scenario) {
  std::printf("imu serial:%s\n", b.imu_pty.slavePath().c_str());
  std::printf("gps gpsd:127.0.0.1:%s\n", b.gpsd.port().c_str());
  std::printf("camera aravis:%s\n", b.camera.deviceId().c_str());
  std::printf("camera_trigger Software\n");
  std::printf("t0_monotonic_ns %lld\n", static_cast<long long>(b.t0));
  std::printf("t0_utc_ns %lld\n", static_cast<long long>(b.utc_t0));
  std::printf("duration_s %.3f\n", scenario.duration_s);
  std::printf("ready\n");
  std::fflush(stdout);
}

/// Serves the three streams from T0 until they end (or a signal), lets the readers drain, stops.
void serve(const EmitArgs& a, const sim::Scenario& scenario, EmitAllBench& b, hil::RenderAhead& render) {
  b.imu_w.start(b.imu_pty.masterFd(), simImuChunks(scenario), b.t0);
  b.gps_w.start(b.gps_pty.masterFd(), simGpsChunks(scenario, b.utc_t0), b.t0);
  b.camera.start(render.ring(), b.t0, b.t0);  // device timestamp T0 + t (the ring carries simulation time)
  while (!g_emit_stop.load() && !(b.imu_w.finished() && b.gps_w.finished() && b.camera.finished()))
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  b.end_lag_s = nsToSeconds(hil::monotonicNowNs() - b.t0) - scenario.duration_s;
  // Let the readers drain (gpsd forwards the last fix, the client pops the last frame).
  const TimeNs linger_end = hil::monotonicNowNs() + secondsToNs(a.linger_s);
  while (!g_emit_stop.load() && hil::monotonicNowNs() < linger_end)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  b.imu_w.stop();
  b.gps_w.stop();
  b.camera.stop();
  render.stop();
  b.imu_w.join();
  b.gps_w.join();
  b.camera.join();
  render.join();
}

double meanRenderMs(const hil::RenderAheadStats& rs) {
  return rs.rendered > 0 ? rs.render_ms_total / static_cast<double>(rs.rendered) : 0.0;
}

/// What every stream did, on stderr.
void reportEmitAll(const EmitAllBench& b, const hil::RenderAheadStats& rs, double preroll_s, bool stopped) {
  const auto cs = b.camera.stats();
  const auto& imu_w = b.imu_w;
  const auto& gps_w = b.gps_w;
  std::fprintf(stderr,
               "emit all: imu %llu bytes (%llu writes late > 2 ms, max %.1f ms; %llu bytes not accepted); gps %llu "
               "bytes (%llu late, %llu not accepted); camera %llu triggered, %llu sent (%llu late > 5 ms), %llu dropped "
               "(trigger not taken), %llu fills without a frame, %llu triggers never taken%s\n",
               static_cast<unsigned long long>(imu_w.bytesWritten()), static_cast<unsigned long long>(imu_w.chunksLate()),
               imu_w.maxLateMs(), static_cast<unsigned long long>(imu_w.bytesUnwritten()),
               static_cast<unsigned long long>(gps_w.bytesWritten()), static_cast<unsigned long long>(gps_w.chunksLate()),
               static_cast<unsigned long long>(gps_w.bytesUnwritten()), static_cast<unsigned long long>(cs.triggered),
               static_cast<unsigned long long>(cs.served), static_cast<unsigned long long>(cs.late),
               static_cast<unsigned long long>(cs.not_taken), static_cast<unsigned long long>(cs.underruns),
               static_cast<unsigned long long>(cs.triggers_abandoned), stopped ? " (stopped by signal)" : "");
  std::fprintf(stderr,
               "emit all: render ahead: %llu of %llu frames rendered (%llu in the pre-roll, %.1f s), %.1f ms mean, %.1f "
               "ms max; ring %zu frames, at most %zu queued; behind real time: %llu frames late (max lag %.0f ms), %llu "
               "skipped; ended %.2f s after the scenario\n",
               static_cast<unsigned long long>(rs.rendered), static_cast<unsigned long long>(rs.events),
               static_cast<unsigned long long>(rs.preroll_frames), preroll_s, meanRenderMs(rs), rs.render_ms_max,
               rs.ring_capacity, rs.ring_max_occupancy, static_cast<unsigned long long>(rs.late), rs.max_lag_ms,
               static_cast<unsigned long long>(rs.skipped), b.end_lag_s);
  if (rs.late > 0 || rs.skipped > 0)
    std::fprintf(stderr, "emit all: WARNING: rendering fell behind real time (%llu frames late, max lag %.0f ms, %llu skipped)\n",
                 static_cast<unsigned long long>(rs.late), rs.max_lag_ms, static_cast<unsigned long long>(rs.skipped));
  for (const auto& [what, err] : {std::pair<const char*, std::string>{"rendering", rs.error},
                                  {"imu stream", imu_w.error()}, {"gps stream", gps_w.error()}})
    if (!err.empty()) std::fprintf(stderr, "tamar emit all: %s failed: %s\n", what, err.c_str());
}

/// Every byte accepted, every frame taken, nothing failed, not stopped.
bool emitAllComplete(const EmitAllBench& b, const hil::RenderAheadStats& rs, bool stopped) {
  const auto cs = b.camera.stats();
  return b.imu_w.bytesUnwritten() == 0 && b.gps_w.bytesUnwritten() == 0 && cs.not_taken == 0 && cs.underruns == 0 &&
         rs.skipped == 0 && rs.error.empty() && b.imu_w.error().empty() && b.gps_w.error().empty() && rs.events > 0 &&
         cs.served == rs.events && !stopped;
}

/// --summary: the figures of the report as JSON.
nlohmann::json emitAllSummary(const sim::Scenario& scenario, const EmitAllBench& b, const hil::RenderAheadStats& rs,
                              double preroll_s, double wall_s, bool stopped, bool complete) {
  const auto cs = b.camera.stats();
  nlohmann::json j;
  j["scenario"] = scenario.name;
  j["seed"] = scenario.seed;
  j["duration_s"] = scenario.duration_s;
  j["t0_monotonic_ns"] = b.t0;
  j["t0_utc_ns"] = b.utc_t0;
  j["preroll_s"] = preroll_s;
  j["wall_s"] = wall_s;
  j["ended_after_scenario_s"] = b.end_lag_s;
  j["stopped_by_signal"] = stopped;
  j["complete"] = complete;
  auto writer = [](const hil::PacedWriter& w) {
    return nlohmann::json{{"bytes_written", w.bytesWritten()},  {"writes", w.chunksWritten()},
                          {"writes_late", w.chunksLate()},       {"max_late_ms", w.maxLateMs()},
                          {"bytes_not_accepted", w.bytesUnwritten()}, {"writes_not_accepted", w.chunksUnwritten()},
                          {"error", w.error()}};
  };
  j["imu"] = writer(b.imu_w);
  j["gps"] = writer(b.gps_w);
  j["camera"] = {{"triggered", cs.triggered}, {"sent", cs.served},          {"sent_late", cs.late},
                 {"dropped_not_taken", cs.not_taken}, {"fills_without_frame", cs.underruns},
                 {"triggers_never_taken", cs.triggers_abandoned}};
  j["render"] = {{"events", rs.events},
                 {"rendered", rs.rendered},
                 {"preroll_frames", rs.preroll_frames},
                 {"late", rs.late},
                 {"skipped", rs.skipped},
                 {"max_lag_ms", rs.max_lag_ms},
                 {"mean_ms", meanRenderMs(rs)},
                 {"max_ms", rs.render_ms_max},
                 {"ring_capacity", rs.ring_capacity},
                 {"ring_max_occupancy", rs.ring_max_occupancy},
                 {"error", rs.error}};
  return j;
}

/// `emit all`: every sensor of a simulated scenario through its real interface, one clock. The
/// frames are rendered ahead into a bounded ring by a render thread (memory does not grow with
/// the route); IMU and GPS are generated as they are written, each stream by its own simulator
/// (same scenario and seed: the same events).
int runEmitAll(const EmitArgs& a) {
  const auto wall0 = std::chrono::steady_clock::now();
  auto wallS = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count(); };
  const auto spec = hil::parseSourceSpec(a.from, "all");
  if (spec.kind != "sim") throw std::invalid_argument("tamar emit all: --from must be sim:SCENARIO");
  const sim::Scenario scenario = loadScenarioFor(spec.arg, a.overrides, seedFrom(a.seed));
  hil::GigeCameraEmitterOptions co;
  co.interface_address = a.camera_address;
  const hil::RenderAheadOptions ro = renderAheadOptionsOf(a, co);
  const auto expected =
      static_cast<std::size_t>(std::ceil(scenario.duration_s * scenario.camera.timing.rate_hz));
  std::fprintf(stderr, "emit all: %s seed %llu, %.1f s (%zu frames): rendering ahead into a ring of %zu frames\n",
               scenario.name.c_str(), static_cast<unsigned long long>(scenario.seed), scenario.duration_s, expected,
               ro.ring_frames);
  EmitAllBench bench(co);  // the interfaces, before the start instant is chosen
  std::signal(SIGINT, onEmitSignal);
  std::signal(SIGTERM, onEmitSignal);
  hil::RenderAhead render(ro);
  render.start([&scenario]() -> std::unique_ptr<hil::FrameProducer> { return std::make_unique<RenderedRoute>(scenario); });
  preroll(a, render, expected);
  const double preroll_s = wallS();
  std::fprintf(stderr, "\nemit all: pre-roll of %zu frames in %.1f s\n", render.ring()->size(), preroll_s);
  if (!render.stats().error.empty() || g_emit_stop.load()) {
    render.stop();
    render.join();
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    if (g_emit_stop.load()) {
      std::fprintf(stderr, "emit all: stopped by signal during the pre-roll\n");
      return 2;
    }
    std::fprintf(stderr, "tamar emit all: rendering failed: %s\n", render.stats().error.c_str());
    return 1;
  }
  // One start instant T0 on CLOCK_MONOTONIC, at a whole second of UTC: simulation time t is
  // served at T0 + t, NMEA says UTC(T0) + t, the camera's device clock reads T0 + t.
  bench.t0 = hil::wholeSecondStart(secondsToNs(a.start_delay_s < 0 ? 3.0 : a.start_delay_s), &bench.utc_t0);
  render.setStart(bench.t0);
  announce(bench, scenario);
  serve(a, scenario, bench, render);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  const bool stopped = g_emit_stop.load();
  const auto rs = render.stats();
  reportEmitAll(bench, rs, preroll_s, stopped);
  const bool complete = emitAllComplete(bench, rs, stopped);
  if (!a.summary.empty()) {
    std::ofstream f(a.summary);
    f << emitAllSummary(scenario, bench, rs, preroll_s, wallS(), stopped, complete).dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "tamar emit all: cannot write the summary '%s'\n", a.summary.c_str());
      return 1;
    }
  }
  return complete ? 0 : 2;
}

int runEmit(EmitArgs a) {
  a.faults.validate();
  if (a.sensor == "all") return runEmitAll(a);
  if (const auto s = seedFrom(a.seed); s && hil::parseSourceSpec(a.from, a.sensor).kind != "sim") a.faults.seed = *s;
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
    sub->add_option("--ring-frames", a->ring_frames,
                    "all: frames rendered ahead (the ring's capacity, 480 KB each; the pre-roll fills it)")
        ->capture_default_str()
        ->check(CLI::Range(1, 100000));
    sub->add_option("--preroll", a->preroll_s,
                    "all: at most this many seconds of rendering ahead before the clock starts (stops earlier when "
                    "the ring is full)")
        ->capture_default_str()
        ->check(nonNegativeFinite());
    sub->add_option("--summary", a->summary, "all: write every counter (streams, camera, render lag) as JSON here");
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
        ->check(seedNumber());
    return sub;
  };
  c.run = [a]() { return runEmit(*a); };
  return c;
}

}  // namespace tamar::tools
