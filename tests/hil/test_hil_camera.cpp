// Aravis camera driver against Aravis's in-process fake camera (interface "Fake" only: nothing
// leaves the process), fed with our own frames through the fill-pattern hook.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <random>

#include "tamar/hil/aravis_camera.hpp"

namespace tamar::hil {
namespace {

AravisCameraOptions fakeOptions() {
  AravisCameraOptions o;
  o.device_id = "Fake_1";
  o.interfaces = {"Fake"};
  o.frame_rate_hz = 100.0;
  o.stamp = CameraStamp::kDevice;
  return o;
}

cv::Mat seededImage(int seed) {
  cv::Mat m(600, 800, CV_8UC1);
  cv::RNG rng(static_cast<std::uint64_t>(seed));  // seeded; cv::RNG is deterministic
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

TEST(HilCamera, FakeCameraDeliversOurFramesPixelExactWithTheirTimestamps) {
  AravisCameraSource cam(fakeOptions());
  ASSERT_NE(cam.fakeCamera(), nullptr);
  FakeCameraFeeder feeder(cam.fakeCamera());
  constexpr int kFrames = 8;
  std::vector<cv::Mat> sent;
  for (int i = 0; i < kFrames; ++i) {
    sent.push_back(seededImage(100 + i));
    feeder.push(CameraFrame{1'000'000'000LL + i * 66'666'667LL, 0, 0.0, sent.back()});
  }
  // Buffers filled before the feeder was attached (default pattern) come first: skip those by
  // matching the first of our timestamps. (Their stamps are the fake camera's clock, which is
  // the wall clock in Debian's Aravis: a test that skipped only stamps below ours failed under
  // the sanitizers, where such a buffer arrived first.)
  CameraFrame f;
  int matched = 0;
  for (int attempt = 0; attempt < 40 && matched < kFrames; ++attempt) {
    ASSERT_EQ(cam.next(f, 3000), ReadStatus::kOk);
    if (matched == 0 && f.t_ns != 1'000'000'000LL) continue;
    ASSERT_EQ(f.t_ns, 1'000'000'000LL + matched * 66'666'667LL);
    ASSERT_EQ(f.image.type(), CV_8UC1);
    ASSERT_EQ(f.image.size(), sent[matched].size());
    EXPECT_EQ(cv::norm(f.image, sent[matched], cv::NORM_INF), 0.0) << "frame " << matched;
    EXPECT_GT(cam.lastHostTimestampNs(), 0);
    ++matched;
  }
  EXPECT_EQ(matched, kFrames);
  EXPECT_EQ(feeder.served(), static_cast<std::uint64_t>(kFrames));
}

TEST(HilCamera, StoppedCameraIsReportedWithinTheTimeout) {
  AravisCameraSource cam(fakeOptions());
  CameraFrame f;
  ASSERT_EQ(cam.next(f, 3000), ReadStatus::kOk);
  FakeCameraFeeder feeder(cam.fakeCamera(), 50);
  feeder.stopDelivery();
  // Drain what was in flight, then the camera must go quiet and next() must return.
  int status_timeouts = 0;
  for (int i = 0; i < 20 && status_timeouts == 0; ++i) {
    const TimeNs t0 = monotonicNowNs();
    const ReadStatus s = cam.next(f, 300);
    const TimeNs waited = monotonicNowNs() - t0;
    if (s == ReadStatus::kTimeout) {
      ++status_timeouts;
      EXPECT_GE(waited, 250'000'000);
      EXPECT_LT(waited, 5'000'000'000LL);  // bounded (generous: the machine is loaded)
    }
  }
  EXPECT_EQ(status_timeouts, 1);
  EXPECT_GE(cam.counters().timeouts, 1U);
}

TEST(HilCamera, FrameIdsFromTheFakeCameraWrapWithoutFalseGaps) {
  auto o = fakeOptions();
  o.frame_rate_hz = 400.0;
  AravisCameraSource cam(o);
  CameraFrame f;
  std::uint64_t first = 0, last = 0;
  // Fake frame ids start at 65401: 200 frames cross the 16-bit wrap.
  for (int i = 0; i < 200; ++i) {
    ASSERT_EQ(cam.next(f, 3000), ReadStatus::kOk);
    if (i == 0) first = f.frame_id;
    else EXPECT_GT(f.frame_id, last);
    last = f.frame_id;
  }
  const auto c = cam.counters();
  EXPECT_NE(c.detail.find("wraps 1"), std::string::npos) << c.detail;
  EXPECT_EQ(c.dropped, 0U) << c.detail;
  EXPECT_EQ(last - first, 199U);
}

TEST(HilCamera, FrameIdTrackerCountsGapsAcrossWraps) {
  FrameIdTracker t(65536);
  EXPECT_EQ(t.update(65533), 65533U);
  EXPECT_EQ(t.update(65534), 65534U);
  EXPECT_EQ(t.update(65535), 65535U);
  EXPECT_EQ(t.update(0), 65536U);
  EXPECT_EQ(t.gaps(), 0U);
  EXPECT_EQ(t.update(3), 65539U);  // 1 and 2 lost
  EXPECT_EQ(t.gaps(), 1U);
  EXPECT_EQ(t.missing(), 2U);
  EXPECT_EQ(t.wraps(), 1U);
}

TEST(HilCamera, MissingDeviceAndBadOptionsAreClearErrors) {
  auto o = fakeOptions();
  o.device_id = "Fake_does_not_exist";
  try {
    AravisCameraSource cam(o);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("Fake_does_not_exist"), std::string::npos);
  }
  auto bad = fakeOptions();
  bad.n_buffers = 0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace tamar::hil
