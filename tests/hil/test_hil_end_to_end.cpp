// End to end on loopback, as a bench engineer runs it: `tamar emit all` serves a short simulated
// scenario through the real interfaces (SiIMU02 bytes on a pty, NMEA on a pty read by a private
// gpsd, rendered frames as a GigE Vision camera on 127.0.0.1), `tamar hil` estimates live from
// them, and the result is compared with the offline `tamar run` of the same scenario and seed.
// Then `tamar replay` of the live recording must give the live trajectory again, byte for byte.
//
// Tolerances (docs/hil.md, "End-to-end bench", has the measurements behind them):
//   - every frame arrives, none lost or corrupt, all IMU samples and GPS epochs counted;
//   - frame stamps: T0 + simulation time + the camera's fitted offset (the running minimum of
//     host arrival - device stamp: it only falls), 0 to 50 ms (measured 0.6-17.6 ms, the upper
//     end under two extra busy loops: the first frame's transfer);
//   - position vs `tamar run` while GPS anchors the estimate (before the outage): 0.10 m
//     (measured 1-2 cm: NMEA's 1e-5 arc-minute resolution and the camera offset). A wrong world
//     origin (metres), a clock offset of 50 ms or more (15 cm at 3 m/s) or a frame handed over
//     after the GPS fix it precedes (3.7 m) fails it;
//   - position vs `tamar run` over the whole run, outage included: 0.50 m (measured up to 6 cm;
//     the outage's dead reckoning amplifies the small differences, and gpsd reports the outage
//     one epoch late);
//   - `tamar replay` of the recording: trajectory.tum identical.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tamar/test/data.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// A child process with its stdout on a pipe (stderr to a file); killed on destruction.
class Child {
 public:
  Child(const std::vector<std::string>& args, const fs::path& log) {
    int p[2];
    if (::pipe2(p, O_CLOEXEC) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);  // its own group: gpsd and friends go with it on kill
      ::dup2(p[1], 1);
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) ::dup2(fd, 2);
      ::unsetenv("DISPLAY");
      ::unsetenv("WAYLAND_DISPLAY");
      std::vector<char*> argv;
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(p[1]);
    out_ = p[0];
  }
  ~Child() {
    if (pid_ > 0 && !exited_) {
      ::kill(-pid_, SIGTERM);
      ::kill(-pid_, SIGCONT);  // a paused child must run to act on it
      if (!wait(5)) {
        ::kill(-pid_, SIGKILL);
        wait(5);
      }
    }
    if (out_ >= 0) ::close(out_);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  /// Reads stdout lines until one starts with `last` or `seconds` pass; false on timeout or EOF.
  bool readUntil(const std::string& last, double seconds, std::vector<std::string>& lines) {
    const auto deadline = Clock::now() + std::chrono::duration<double>(seconds);
    std::string buf;
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) return false;
      pollfd pf{out_, POLLIN, 0};
      if (::poll(&pf, 1, static_cast<int>(left)) <= 0) continue;
      char c[4096];
      const ssize_t n = ::read(out_, c, sizeof c);
      if (n <= 0) return false;
      buf.append(c, static_cast<std::size_t>(n));
      std::size_t nl = 0;
      while ((nl = buf.find('\n')) != std::string::npos) {
        lines.push_back(buf.substr(0, nl));
        buf.erase(0, nl + 1);
        if (lines.back().rfind(last, 0) == 0) return true;
      }
    }
  }
  /// Waits at most `seconds` for the exit; drains stdout meanwhile.
  bool wait(double seconds) {
    if (exited_) return true;
    const auto deadline = Clock::now() + std::chrono::duration<double>(seconds);
    for (;;) {
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return true;
      }
      if (Clock::now() >= deadline) return false;
      if (out_ >= 0) {
        pollfd pf{out_, POLLIN, 0};
        if (::poll(&pf, 1, 50) > 0) {
          char c[4096];
          if (::read(out_, c, sizeof c) <= 0) {
            ::close(out_);
            out_ = -1;
          }
        }
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    }
  }
  /// Stops / continues the child (and its group) without ending it.
  void pause() {
    if (pid_ > 0 && !exited_) ::kill(-pid_, SIGSTOP);
  }
  void resume() {
    if (pid_ > 0 && !exited_) ::kill(-pid_, SIGCONT);
  }
  int code() const { return code_; }
  bool started() const { return pid_ > 0 && out_ >= 0; }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  bool exited_ = false;
  int code_ = -1;
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct Pose {
  double t_s;
  double x, y, z;
};
std::vector<Pose> loadTum(const fs::path& p) {
  std::vector<Pose> out;
  std::ifstream f(p);
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    Pose q{};
    ls >> q.t_s >> q.x >> q.y >> q.z;
    out.push_back(q);
  }
  return out;
}

std::size_t dataRows(const fs::path& csv) {
  std::ifstream f(csv);
  std::string line;
  std::size_t n = 0;
  while (std::getline(f, line))
    if (!line.empty() && line[0] != '#') ++n;
  return n;
}

const std::vector<std::string> kScenario = {"--set", "duration_s=7", "--set", "outage.start_s=3.5",
                                            "--set", "route.start_hold_s=0", "--seed", "1"};

TEST(HilEndToEnd, EmittedSensorsThroughRealInterfacesMatchTheOfflineRunAndReplayIdentically) {
  const auto wall0 = Clock::now();
  const fs::path dir = fs::temp_directory_path() / ("tamar-test-hil-e2e-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string tamar = (tamar::test::binDir() / "tamar").string();
  auto with = [&](std::vector<std::string> a, const std::vector<std::string>& more) {
    a.insert(a.end(), more.begin(), more.end());
    return a;
  };
  // The offline run renders while the emitter renders (two cores); it is paused while the live
  // bench runs, so that it cannot starve it.
  Child run(with({tamar, "run", "halton_quay", "--estimators", "paper", "--no-plots", "--out", (dir / "run").string()},
                 kScenario),
            dir / "run.log");
  // The whole route (140 frames) is rendered ahead before the clock starts, as before the ring: this
  // test is about the interfaces and the clocks, not about rendering in real time on a loaded
  // machine (the no-reader test below streams through a small ring). Measured at load 14: 1 s a
  // frame, and 19 frames rendered during the live part (a 140 s pre-roll cap) put the live
  // estimate 3.6 m off (frames handed over after the GPS fix they precede).
  Child emit(with({tamar, "emit", "all", "--from", "sim:halton_quay", "--start-delay", "3", "--ring-frames", "160",
                   "--preroll", "400"},
                  kScenario),
             dir / "emit.log");
  ASSERT_TRUE(run.started() && emit.started());
  std::vector<std::string> lines;
  ASSERT_TRUE(emit.readUntil("ready", 400, lines)) << "emit all did not get ready:\n" << slurp(dir / "emit.log");
  std::map<std::string, std::string> ep;
  for (const auto& l : lines)
    if (const auto sp = l.find(' '); sp != std::string::npos) ep[l.substr(0, sp)] = l.substr(sp + 1);
  for (const char* k : {"imu", "gps", "camera", "camera_trigger", "t0_monotonic_ns"})
    ASSERT_TRUE(ep.count(k)) << "emit all printed no '" << k << "' line";
  const double t0_s = static_cast<double>(std::stoll(ep["t0_monotonic_ns"])) * 1e-9;
  const bool run_was_running = !run.wait(0);
  run.pause();

  Child hil(with({tamar, "hil", "--camera", ep["camera"], "--aravis-interfaces", "GigEVision", "--camera-trigger",
                  ep["camera_trigger"], "--imu", ep["imu"], "--gps", ep["gps"], "--calib", "sim:halton_quay", "--out",
                  (dir / "hil").string(), "--idle-ms", "4000", "--quiet"},
                 kScenario),
            dir / "hil.log");
  ASSERT_TRUE(hil.wait(90)) << "tamar hil did not finish:\n" << slurp(dir / "hil.log");
  run.resume();
  EXPECT_EQ(hil.code(), 0) << slurp(dir / "hil.log");
  ASSERT_TRUE(emit.wait(30)) << slurp(dir / "emit.log");
  EXPECT_EQ(emit.code(), 0) << "the emitter lost or could not serve something:\n" << slurp(dir / "emit.log");
  ASSERT_TRUE(run.wait(150)) << slurp(dir / "run.log");
  ASSERT_EQ(run.code(), 0) << slurp(dir / "run.log");
  Child replay({tamar, "replay", (dir / "hil").string(), "--out", (dir / "replay").string()}, dir / "replay.log");
  ASSERT_TRUE(replay.wait(90)) << slurp(dir / "replay.log");
  ASSERT_EQ(replay.code(), 0) << slurp(dir / "replay.log");

  // Nothing lost: every message the simulator made reached the estimator, every counter is clean.
  const auto m = nlohmann::json::parse(slurp(dir / "hil/metrics.json"));
  const auto rm = nlohmann::json::parse(slurp(dir / "run/metrics.json"));
  const auto frames = rm["frames"].get<std::uint64_t>();
  EXPECT_EQ(m["frames"].get<std::uint64_t>(), frames);
  EXPECT_EQ(m["imu"].get<std::size_t>(), dataRows(dir / "run/log/mav0/imu0/data.csv"));
  const std::size_t gps_epochs = dataRows(dir / "run/log/mav0/gps0/data.csv");
  // gpsd does not report the first epoch after the fix is lost (docs/hil.md): one epoch fewer.
  EXPECT_GE(m["gps"].get<std::size_t>() + 1, gps_epochs);
  EXPECT_LE(m["gps"].get<std::size_t>(), gps_epochs);
  for (const auto& [name, c] : m["sources"].items()) {
    EXPECT_EQ(c["corrupt"].get<std::uint64_t>(), 0U) << name << ": " << c["detail"];
    EXPECT_EQ(c["dropped"].get<std::uint64_t>(), 0U) << name << ": " << c["detail"];
    if (name.rfind("camera", 0) == 0) {
      EXPECT_EQ(c["delivered"].get<std::uint64_t>(), frames) << c["detail"];
      EXPECT_NE(c["detail"].get<std::string>().find("missing 0"), std::string::npos) << c["detail"];
    }
  }
  const auto rec = nlohmann::json::parse(slurp(dir / "hil/recording.json"));
  EXPECT_EQ(rec["imu"]["sequence_gaps"].get<std::uint64_t>(), 0U);
  EXPECT_EQ(rec["cam"]["frame_id_gaps"].get<std::uint64_t>(), 0U);
  EXPECT_EQ(rec["cam"]["rows"].get<std::uint64_t>(), frames);

  // The live trajectory against the offline one, frame by frame.
  const auto live = loadTum(dir / "hil/trajectory.tum");
  const auto offline = loadTum(dir / "run/paper.tum");
  ASSERT_EQ(live.size(), offline.size());
  const double outage_start_s = rm["outage"]["start_s"].get<double>();
  double max_anchored_m = 0, max_all_m = 0, min_offset_s = 1e9, max_offset_s = -1e9, rises_s = 0;
  for (std::size_t i = 0; i < live.size(); ++i) {
    const double offset_s = live[i].t_s - t0_s - offline[i].t_s;
    if (i > 0) rises_s = std::max(rises_s, offset_s - (live[i - 1].t_s - t0_s - offline[i - 1].t_s));
    min_offset_s = std::min(min_offset_s, offset_s);
    max_offset_s = std::max(max_offset_s, offset_s);
    const double d = std::hypot(live[i].x - offline[i].x, live[i].y - offline[i].y, live[i].z - offline[i].z);
    max_all_m = std::max(max_all_m, d);
    if (offline[i].t_s < outage_start_s) max_anchored_m = std::max(max_anchored_m, d);
  }
  std::printf("hil vs run: %zu frames, stamp offset %.3f..%.3f ms, max position difference %.3f m while GPS anchored, "
              "%.3f m overall; test wall %.1f s%s\n",
              live.size(), min_offset_s * 1e3, max_offset_s * 1e3, max_anchored_m, max_all_m,
              std::chrono::duration<double>(Clock::now() - wall0).count(),
              run_was_running ? " (tamar run paused during the live part)" : "");
  EXPECT_GE(min_offset_s, -1e-5);  // TUM keeps 1 us
  EXPECT_LE(max_offset_s, 0.050);
  EXPECT_LE(rises_s, 2e-6);  // a running minimum never rises
  EXPECT_LE(max_anchored_m, 0.10);
  EXPECT_LE(max_all_m, 0.50);

  // The recording replays, in its recorded order, to the live result exactly.
  EXPECT_EQ(slurp(dir / "replay/trajectory.tum"), slurp(dir / "hil/trajectory.tum"));
  const auto pm = nlohmann::json::parse(slurp(dir / "replay/metrics.json"));
  EXPECT_EQ(pm["order"], "arrival");
  EXPECT_EQ(pm["status"], m["status"]);
  if (!HasFailure()) fs::remove_all(dir);
}

// Nobody reads the IMU pty, nobody acquires the camera: the streams keep their pacing, drop what
// is not taken (counted, reported, exit code 2) and end on time; the frames were rendered ahead
// through a ring of 8 that never held more.
TEST(HilEndToEnd, EmitAllWithNobodyReadingFinishesOnTimeAndCountsTheDrops) {
  const fs::path dir = fs::temp_directory_path() / ("tamar-test-hil-noreader-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string tamar = (tamar::test::binDir() / "tamar").string();
  const double duration_s = 6.0;
  Child emit({tamar, "emit", "all", "--from", "sim:halton_quay", "--set", "duration_s=6", "--seed", "1", "--ring-frames",
              "8", "--start-delay", "0", "--linger", "0", "--summary", (dir / "summary.json").string()},
             dir / "emit.log");
  ASSERT_TRUE(emit.started());
  std::vector<std::string> lines;
  ASSERT_TRUE(emit.readUntil("ready", 120, lines)) << slurp(dir / "emit.log");
  const auto ready = Clock::now();
  // Due: the start instant is under 1 s away (a whole UTC second), the route lasts 6 s; the
  // camera gives up a frame 1 s after its due time. 3.5 s of slack for a loaded machine.
  ASSERT_TRUE(emit.wait(duration_s + 1.0 + 1.0 + 3.5)) << "emit all did not end on time:\n" << slurp(dir / "emit.log");
  const double after_ready_s = std::chrono::duration<double>(Clock::now() - ready).count();
  EXPECT_EQ(emit.code(), 2) << "frames nobody took must make the exit code 2:\n" << slurp(dir / "emit.log");
  const auto j = nlohmann::json::parse(slurp(dir / "summary.json"));
  std::printf("no reader: ended %.2f s after ready, %.2f s after the scenario; render %s; camera %s; imu %s\n",
              after_ready_s, j["ended_after_scenario_s"].get<double>(), j["render"].dump().c_str(),
              j["camera"].dump().c_str(), j["imu"].dump().c_str());
  EXPECT_FALSE(j["complete"].get<bool>());
  EXPECT_LT(j["ended_after_scenario_s"].get<double>(), 1.0 + 1.5);
  const auto& r = j["render"];
  EXPECT_EQ(r["ring_capacity"].get<int>(), 8);
  EXPECT_LE(r["ring_max_occupancy"].get<int>(), 8);
  EXPECT_EQ(r["rendered"].get<std::uint64_t>() + r["skipped"].get<std::uint64_t>(), r["events"].get<std::uint64_t>());
  EXPECT_GE(r["events"].get<std::uint64_t>(), 100U);  // 6 s at 20 Hz
  const auto& c = j["camera"];
  EXPECT_EQ(c["sent"].get<std::uint64_t>(), 0U);  // nobody acquired
  EXPECT_EQ(c["dropped_not_taken"].get<std::uint64_t>(), c["triggered"].get<std::uint64_t>());
  EXPECT_EQ(c["triggered"].get<std::uint64_t>(), r["rendered"].get<std::uint64_t>());
  // The IMU pty's buffer fills, then every write is counted as not accepted; the GPS pty is read
  // by the private gpsd.
  const auto& imu = j["imu"];
  EXPECT_NEAR(imu["writes"].get<double>(), 6.0 * 250.0, 1.0);  // 6 s at 250 Hz, both ends included
  EXPECT_GT(imu["bytes_not_accepted"].get<std::uint64_t>(), 0U);
  EXPECT_EQ(j["gps"]["bytes_not_accepted"].get<std::uint64_t>(), 0U);
  const std::string log = slurp(dir / "emit.log");
  EXPECT_NE(log.find("dropped (trigger not taken)"), std::string::npos) << log;
  EXPECT_NE(log.find("render ahead:"), std::string::npos) << log;
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
