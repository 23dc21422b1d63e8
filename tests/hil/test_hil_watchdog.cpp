// The live bench's watchdog: a camera that stops, an IMU that goes silent and a GPS that floods
// garbage are each reported after --idle-ms of silence (nothing usable) and counted, the run ends
// by itself once every source is silent, and the recording stays consistent (every row handed to
// the estimator is in the log, and it loads back).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <opencv2/core.hpp>
#include <random>
#include <thread>

#include "tamar/hil/gps_sources.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/hil/serial_port.hpp"
#include "tamar/hil/session.hpp"

namespace tamar::hil {
namespace {

namespace fs = std::filesystem;

class NullOdometry : public Odometry {
 public:
  std::string name() const override { return "null"; }
  void addImu(const ImuSample&) override {}
  void addGps(const GpsFix&, const Eigen::Vector3d&) override {}
  PoseEstimate addFrame(const CameraFrame& f) override {
    PoseEstimate e;
    e.t_ns = f.t_ns;
    return e;
  }
};

/// Delivers `n` messages at `period_ns` on the host clock, then never again (times out).
template <class Base, class Msg>
class StoppingSource : public Base {
 public:
  StoppingSource(int n, TimeNs period_ns) : n_(n), period_ns_(period_ns), t0_(monotonicNowNs()) {}
  std::string describe() const override { return "stopping"; }
  ReadStatus next(Msg& out, int timeout_ms) override {
    if (i_ >= n_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
      ++timeouts_;
      return ReadStatus::kTimeout;
    }
    const TimeNs due = t0_ + static_cast<TimeNs>(i_) * period_ns_;
    while (monotonicNowNs() < due) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    fill(out, due);
    ++i_;
    return ReadStatus::kOk;
  }
  SourceCounters counters() const override {
    SourceCounters c;
    c.delivered = static_cast<std::uint64_t>(i_);
    c.timeouts = timeouts_;
    return c;
  }

 private:
  static void fill(ImuSample& s, TimeNs t) {
    s.t_ns = t;
    s.accel_mps2 = {0, 0, 9.81};
  }
  static void fill(CameraFrame& f, TimeNs t) {
    f.t_ns = t;
    f.image = cv::Mat(8, 8, CV_8UC1, cv::Scalar(100));
  }
  int n_, i_ = 0;
  TimeNs period_ns_, t0_;
  std::uint64_t timeouts_ = 0;
};

TEST(HilWatchdog, StoppedCameraSilentImuAndGarbageGpsAreReportedCountedAndTheRecordingHolds) {
  const fs::path dir = fs::temp_directory_path() / ("tamar-test-watchdog-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  StoppingSource<CameraSource, CameraFrame> camera(10, 50'000'000);  // 0.5 s of frames, then nothing
  StoppingSource<ImuSource, ImuSample> imu(100, 4'000'000);          // 0.4 s of samples, then nothing
  // The GPS: a receiver on a pty that sends nothing but garbage (no '$'), for longer than the run.
  PtyPair pty(SerialOptions{.baud = 9600, .stop_bits = 1, .low_latency = false});
  NmeaSerialSource gps(pty.slavePath(), SerialOptions{.baud = 9600, .stop_bits = 1, .low_latency = false});
  pty.releaseSlave();
  std::atomic<bool> stop{false};
  std::uint64_t garbage_sent = 0;
  std::thread flood([&] {
    std::mt19937 rng(19);
    std::uint8_t buf[256];
    while (!stop.load()) {
      for (auto& b : buf) {
        b = static_cast<std::uint8_t>(rng());
        if (b == '$' || b == '!') b = 'x';
      }
      const auto n = ::write(pty.masterFd(), buf, sizeof buf);
      if (n > 0) garbage_sent += static_cast<std::uint64_t>(n);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  SessionResult r;
  {
    Recorder rec(dir);
    NullOdometry odo;
    SessionOptions so;
    so.idle_timeout_ms = 400;
    so.duration_s = 20.0;  // a backstop only: the watchdog must end the run long before
    const TimeNs t0 = monotonicNowNs();
    r = runLive(&camera, &imu, &gps, odo, &rec, so);
    const double wall_s = static_cast<double>(monotonicNowNs() - t0) * 1e-9;
    EXPECT_LT(wall_s, 15.0) << "the run did not end when every source went silent";
    EXPECT_EQ(rec.imuRows(), r.imu);
    EXPECT_EQ(rec.frameRows(), r.frames);
  }
  stop = true;
  flood.join();
  EXPECT_EQ(r.frames, 10U);
  EXPECT_EQ(r.imu, 100U);
  EXPECT_EQ(r.gps, 0U);
  // Each source reported once, by name, with the idle limit.
  int camera_w = 0, imu_w = 0, gps_w = 0;
  for (const auto& w : r.warnings) {
    camera_w += w == "camera silent for 400 ms";
    imu_w += w == "imu silent for 400 ms";
    gps_w += w == "gps silent for 400 ms";
  }
  EXPECT_EQ(camera_w, 1);
  EXPECT_EQ(imu_w, 1);
  EXPECT_EQ(gps_w, 1);
  // The garbage is counted, not parsed into fixes.
  bool found = false;
  for (const auto& [name, c] : r.counters)
    if (name.rfind("gps ", 0) == 0) {
      found = true;
      EXPECT_GT(c.garbage_bytes, 0U);
      EXPECT_LE(c.garbage_bytes, garbage_sent);
      EXPECT_EQ(c.delivered, 0U);
    }
  EXPECT_TRUE(found);
  // The recording loads back with exactly what the estimator got.
  const EurocLog log = loadEurocLog(dir);
  EXPECT_EQ(log.imu.size(), 100U);
  EXPECT_EQ(log.frames.size(), 10U);
  EXPECT_EQ(log.gps.size(), 0U);
  EXPECT_EQ(log.arrival.size(), 110U);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tamar::hil
