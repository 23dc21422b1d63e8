// A live bench session with all three sensors served over their real interfaces on loopback:
// SiIMU02 bytes on a pty, NMEA on a pty, frames through Aravis's fake camera. Everything is
// recorded, nothing is lost, and the recording replays through the same log sources.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/core.hpp>

#include "tamar/hil/aravis_camera.hpp"
#include "tamar/hil/emitters.hpp"
#include "tamar/hil/gps_sources.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/hil/session.hpp"
#include "tamar/hil/siimu02_driver.hpp"

namespace tamar::hil {
namespace {

namespace fs = std::filesystem;

class CountingOdometry : public Odometry {
 public:
  std::string name() const override { return "count"; }
  void addImu(const ImuSample&) override { ++imu; }
  void addGps(const GpsFix&, const Eigen::Vector3d& p) override {
    ++gps;
    last_gps_world = p;
  }
  PoseEstimate addFrame(const CameraFrame& f) override {
    ++frames;
    PoseEstimate e;
    e.t_ns = f.t_ns;
    return e;
  }
  int imu = 0, gps = 0, frames = 0;
  Eigen::Vector3d last_gps_world = Eigen::Vector3d::Zero();
};

TEST(HilSession, AllThreeSensorsOverTheirRealInterfacesAreRecordedWithoutLoss) {
  const fs::path dir = fs::temp_directory_path() / ("tamar-test-hil-session-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  // IMU: 250 messages at 250 Hz with 2 % corrupt ones.
  std::vector<wire::Siimu02Message> msgs(250);
  for (std::size_t i = 0; i < msgs.size(); ++i) {
    msgs[i].count = static_cast<std::uint16_t>(i);
    msgs[i].accel_g = {1.0F, 0.0F, 0.0F};
    msgs[i].rate_dps = {0.1F * static_cast<float>(i % 7), 0.0F, 0.0F};
  }
  Siimu02FaultOptions faults;
  faults.corrupt_probability = 0.02;
  faults.seed = 5;
  Siimu02EmitLog imu_log;
  auto imu_chunks = siimu02Schedule(msgs, 4'000'000, faults, &imu_log);
  // GPS: 5 fixes at 4 Hz.
  std::vector<GpsFix> fixes;
  for (int i = 0; i < 5; ++i) {
    GpsFix f;
    f.t_ns = i * 250'000'000LL;
    f.fix_valid = true;
    f.quality = GpsQuality::kGps;
    f.latitude_deg = 50.36 + 1e-5 * i;
    f.longitude_deg = -4.14;
    f.speed_over_ground_mps = 1.1;
    f.hdop = 1.0;
    f.satellites = 8;
    fixes.push_back(f);
  }
  PtyPair imu_pty;
  PtyPair gps_pty(SerialOptions{.baud = 9600, .stop_bits = 1, .low_latency = false});
  Siimu02SerialSource imu(imu_pty.slavePath());
  NmeaSerialSource gps(gps_pty.slavePath(), SerialOptions{.baud = 9600, .stop_bits = 1, .low_latency = false},
                       GpsTimeMap{wire::kDefaultUtcNsAtT0});
  AravisCameraOptions co;
  co.device_id = "Fake_1";
  co.interfaces = {"Fake"};
  co.frame_rate_hz = 10.0;
  AravisCameraSource cam(co);
  constexpr int kFrames = 12;
  {
    FakeCameraFeeder feeder(cam.fakeCamera(), 100);
    for (int i = 0; i < kFrames; ++i) {
      cv::Mat img(600, 800, CV_8UC1);
      cv::RNG rng(static_cast<std::uint64_t>(i + 1));
      rng.fill(img, cv::RNG::UNIFORM, 0, 256);
      feeder.push(CameraFrame{i * 50'000'000LL, 0, 0.0, img});
    }
    Recorder rec(dir);
    imu.setRawTap([&rec](const std::uint8_t* d, std::size_t n, TimeNs t) { rec.writeRawImu(d, n, t); });
    gps.setRawTap([&rec](const std::uint8_t* d, std::size_t n, TimeNs t) { rec.writeRawNmea(d, n, t); });
    PacedWriter imu_writer, gps_writer;
    imu_writer.start(imu_pty.masterFd(), std::move(imu_chunks));
    gps_writer.start(gps_pty.masterFd(), nmeaSchedule(fixes));
    CountingOdometry odo;
    SessionOptions so;
    so.idle_timeout_ms = 1000;  // IMU and GPS end when their emitters go quiet
    so.duration_s = 3.0;        // the fake camera never stops by itself (it repeats the last buffer)
    const auto r = runLive(&cam, &imu, &gps, odo, &rec, so);
    imu_writer.join();
    gps_writer.join();
    EXPECT_EQ(r.imu, imu_log.good.size());
    EXPECT_EQ(static_cast<std::size_t>(odo.imu), imu_log.good.size());
    EXPECT_EQ(r.gps, fixes.size());
    EXPECT_GE(r.frames, static_cast<std::uint64_t>(kFrames));  // ours, after any default-pattern frames
    EXPECT_EQ(imu.counters().corrupt, imu_log.corrupted);
    EXPECT_EQ(rec.imuRows(), imu_log.good.size());
    EXPECT_EQ(rec.frameRows(), r.frames);
    EXPECT_EQ(cam.counters().dropped, 0U);
    // The last fix is 1e-5 * 4 deg of latitude north of the first (the ENU origin): about 4.45 m.
    EXPECT_NEAR(odo.last_gps_world.y(), 4.45, 0.05);
    EXPECT_EQ(r.warnings.size(), 2U);  // IMU and GPS reported silent at the end, none failed
    for (const auto& w : r.warnings) EXPECT_NE(w.find("silent"), std::string::npos) << w;
  }
  // The recording replays: same counts through the log sources, and the raw SiIMU02 bytes decode
  // through the very same driver to the same samples as recorded.
  auto log = std::make_shared<const EurocLog>(loadEurocLog(dir));
  EXPECT_EQ(log->imu.size(), imu_log.good.size());
  EXPECT_EQ(log->gps.size(), fixes.size());
  Siimu02FileSource raw((dir / "raw/siimu02.bin").string());
  ImuSample s;
  std::size_t i = 0;
  while (raw.next(s, 0) == ReadStatus::kOk) {
    ASSERT_LT(i, log->imu.size());
    EXPECT_EQ(s.t_ns, log->imu[i].t_ns) << i;  // same arrival times, same clock fit
    EXPECT_EQ(s.gyro_radps, log->imu[i].gyro_radps) << i;
    ++i;
  }
  EXPECT_EQ(i, log->imu.size());
  EXPECT_EQ(raw.counters().corrupt, imu_log.corrupted);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tamar::hil
