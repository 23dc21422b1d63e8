// Recording, EuRoC logs, source specs and the replay session's time ordering.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <random>
#include <unistd.h>

#include "tamar/hil/emitters.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/hil/session.hpp"
#include "tamar/hil/source_spec.hpp"
#include "tamar/test/data.hpp"

namespace tamar::hil {
namespace {

namespace fs = std::filesystem;

fs::path tempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("tamar-test-hil-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// Records the order messages arrive in.
class OrderOdometry : public Odometry {
 public:
  std::string name() const override { return "order"; }
  void addImu(const ImuSample& s) override { times.push_back(s.t_ns); }
  void addGps(const GpsFix& f, const Eigen::Vector3d& p) override {
    times.push_back(f.t_ns);
    gps_world.push_back(p);
  }
  PoseEstimate addFrame(const CameraFrame& f) override {
    times.push_back(f.t_ns);
    PoseEstimate e;
    e.t_ns = f.t_ns;
    return e;
  }
  std::vector<TimeNs> times;
  std::vector<Eigen::Vector3d> gps_world;
};

TEST(HilRecording, RecorderWritesWhatTheLogReaderReadsBackBitExact) {
  const fs::path dir = tempDir("rec");
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n(0, 1);
  std::vector<ImuSample> imu;
  std::vector<GpsFix> gps;
  std::vector<CameraFrame> frames;
  {
    Recorder rec(dir);
    for (int i = 0; i < 50; ++i) {
      ImuSample s;
      s.t_ns = 1'000'000'000LL + i * 4'000'000LL;
      s.gyro_radps = {n(rng), n(rng), n(rng)};
      s.accel_mps2 = {n(rng), n(rng), 9.8 + n(rng)};
      s.sequence = static_cast<std::uint32_t>(i < 30 ? i : i + 1);  // one gap: 30 missing
      imu.push_back(s);
      rec.writeImu(s);
    }
    for (int i = 0; i < 3; ++i) {
      GpsFix f;
      f.t_ns = 1'000'000'000LL + i * 100'000'000LL;
      f.fix_valid = i != 1;
      f.quality = GpsQuality::kDgps;
      f.latitude_deg = 50.1 + 1e-5 * n(rng);
      f.longitude_deg = -4.1 + 1e-5 * n(rng);
      f.altitude_m = 40.0;
      f.speed_over_ground_mps = 3.1;
      f.course_over_ground_deg = 271.5;
      f.hdop = 0.8;
      f.satellites = 11;
      gps.push_back(f);
      rec.writeGps(f);
    }
    for (int i = 0; i < 2; ++i) {
      CameraFrame f;
      f.t_ns = 1'000'000'000LL + i * 66'666'666LL;
      f.frame_id = static_cast<std::uint64_t>(i);
      f.image = cv::Mat(60, 80, CV_8UC1);
      cv::randu(f.image, 0, 256);
      frames.push_back(f);
      rec.writeFrame(f);
    }
    const std::uint8_t raw[5] = {0x55, 0xAA, 1, 2, 3};
    rec.writeRawImu(raw, 5, 123);
    rec.finish();
  }
  const EurocLog log = loadEurocLog(dir);
  ASSERT_EQ(log.imu.size(), imu.size());
  for (std::size_t i = 0; i < imu.size(); ++i) {
    EXPECT_EQ(log.imu[i].t_ns, imu[i].t_ns);
    EXPECT_EQ(log.imu[i].gyro_radps, imu[i].gyro_radps);  // %.17g round-trips doubles
    EXPECT_EQ(log.imu[i].accel_mps2, imu[i].accel_mps2);
  }
  ASSERT_EQ(log.gps.size(), gps.size());
  EXPECT_EQ(log.gps[1].fix_valid, false);
  EXPECT_EQ(log.gps[2].latitude_deg, gps[2].latitude_deg);
  EXPECT_EQ(log.gps[2].quality, GpsQuality::kDgps);
  ASSERT_EQ(log.frames.size(), 2U);
  LogCameraSource cam(std::make_shared<const EurocLog>(log));
  CameraFrame f;
  ASSERT_EQ(cam.next(f, 0), ReadStatus::kOk);
  EXPECT_EQ(cv::norm(f.image, frames[0].image, cv::NORM_INF), 0.0);
  std::ifstream js(dir / "recording.json");
  std::stringstream ss;
  ss << js.rdbuf();
  EXPECT_NE(ss.str().find("\"sequence_gaps\": 1"), std::string::npos) << ss.str();
  EXPECT_EQ(fs::file_size(dir / "raw/siimu02.bin"), 5U);
  fs::remove_all(dir);
}

TEST(HilRecording, MalformedLogRowNamesFileAndLine) {
  const fs::path dir = tempDir("bad");
  fs::create_directories(dir / "mav0/imu0");
  std::ofstream(dir / "mav0/imu0/data.csv") << "#header\n1,2,3,4,5,6,7\n8,9,x,1,2,3,4\n";
  try {
    loadEurocLog(dir);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("imu0/data.csv:3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(loadEurocLog(dir / "nothing"), std::runtime_error);
  fs::remove_all(dir);
}

TEST(HilRecording, RealEurocFolderLoadsAndReplaysInTimeOrder) {
  TAMAR_REQUIRE_DATA(dir, "euroc-micro-static");
  auto log = std::make_shared<const EurocLog>(loadEurocLog(dir));
  ASSERT_EQ(log->frames.size(), 95U);
  ASSERT_GT(log->imu.size(), 900U);
  LogImuSource imu(log);
  LogCameraSource cam(log);
  OrderOdometry odo;
  const auto r = runReplay(&cam, &imu, nullptr, odo, nullptr);
  EXPECT_EQ(r.frames, 95U);
  EXPECT_EQ(r.imu, log->imu.size());
  ASSERT_EQ(odo.times.size(), r.frames + r.imu);
  for (std::size_t i = 1; i < odo.times.size(); ++i) ASSERT_LE(odo.times[i - 1], odo.times[i]) << i;
}

TEST(HilRecording, RawSiimuFileReplaysWithItsArrivalTimes) {
  const fs::path dir = tempDir("raw");
  std::vector<wire::Siimu02Message> msgs(20);
  for (std::size_t i = 0; i < msgs.size(); ++i) {
    msgs[i].count = static_cast<std::uint16_t>(i + 7);
    msgs[i].accel_g = {1.0F, 0.0F, 0.0F};
  }
  {
    RawStreamWriter w(dir / "imu.bin");
    const auto chunks = siimu02Schedule(msgs, 0, {});
    for (std::size_t i = 0; i < chunks.size(); ++i)
      w.write(chunks[i].bytes.data(), chunks[i].bytes.size(), 5'000'000'000LL + 4'000'000LL * static_cast<TimeNs>(i));
  }
  auto src = makeImuSource("file:" + (dir / "imu.bin").string());
  ImuSample s;
  std::size_t n = 0;
  while (src->next(s, 0) == ReadStatus::kOk) {
    EXPECT_EQ(s.sequence, 7U + n);
    // Gravity on axis 1 maps to +g along imu z (docs/conventions.md, M).
    EXPECT_NEAR(s.accel_mps2.z(), 9.80665, 1e-5);
    ++n;
  }
  EXPECT_EQ(n, msgs.size());
  EXPECT_EQ(src->counters().corrupt, 0U);
  fs::remove_all(dir);
}

TEST(HilRecording, HostileRawIndexIsRejectedNamingTheLineNeverReadOutside) {
  // The .idx of a raw stream is untrusted input: a negative offset used to wrap the unsigned
  // bounds check and read memory before the buffer.
  const fs::path dir = tempDir("idx");
  std::vector<wire::Siimu02Message> msgs(4);
  {
    RawStreamWriter w(dir / "imu.bin");
    const auto chunks = siimu02Schedule(msgs, 0, {});
    for (std::size_t i = 0; i < chunks.size(); ++i)
      w.write(chunks[i].bytes.data(), chunks[i].bytes.size(), 1000 + static_cast<TimeNs>(i));
  }
  const auto size = fs::file_size(dir / "imu.bin");
  EXPECT_EQ(readRawStreamIndex(dir / "imu.bin.idx", size).size(), 4U);  // the recorder's own index is fine
  const std::string big = std::to_string(size);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"1 -68 68\n", "must be >= 0"},
      {"1 0 -1\n", "must be >= 0"},
      {"1 0 " + big + "1\n", "outside"},
      {"1 9223372036854775807 9223372036854775807\n", "outside"},
      {"1 18446744073709551548 68\n", "is not an integer"},  // would be -68 as uint64
      {"1 0 68\n2 10 20\n", "overlaps"},
      {"5 0 68\n4 68 68\n", "back in time"},
      {"-1 0 68\n", "negative"},
      {"1 0x10 4\n", "is not an integer"},
      {"1 0 68 9\n", "expected 'arrival_ns offset length'"},
      {"1 0\n", "expected 'arrival_ns offset length'"},
  };
  for (const auto& [text, why] : cases) {
    { std::ofstream(dir / "imu.bin.idx") << "# header\n" << text; }
    try {
      makeImuSource("file:" + (dir / "imu.bin").string());
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("imu.bin.idx:"), std::string::npos) << e.what();
    }
  }
  fs::remove_all(dir);
}

TEST(HilSourceSpec, BadSpecsAreClearErrors) {
  EXPECT_THROW(parseSourceSpec("ttyUSB0", "imu"), std::invalid_argument);
  try {
    makeImuSource("bogus:x");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bogus"), std::string::npos);
  }
  EXPECT_THROW(makeImuSource("file:/nonexistent/tamar.bin"), std::runtime_error);
  const auto s = parseSourceSpec("gpsd:127.0.0.1:2947", "gps");
  EXPECT_EQ(s.kind, "gpsd");
  EXPECT_EQ(s.arg, "127.0.0.1:2947");
}

}  // namespace
}  // namespace tamar::hil
