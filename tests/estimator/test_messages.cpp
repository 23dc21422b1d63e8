#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tamar/estimator/messages.hpp"

namespace tamar {
namespace {

GpsFix goodFix() {
  GpsFix f;
  f.t_ns = 10 * kNsPerSecond;
  f.fix_valid = true;
  f.quality = GpsQuality::kGps;
  f.latitude_deg = 50.5007;  // Calstock
  f.longitude_deg = -4.2086;
  f.speed_over_ground_mps = 3.0;
  f.course_over_ground_deg = 123.0;
  f.hdop = 1.1;
  f.satellites = 9;
  return f;
}

TEST(Messages, GoodGpsFixIsValid) {
  std::string why;
  EXPECT_TRUE(goodFix().valid(&why)) << why;
}

TEST(Messages, GpsFixLatitudeOutOfRangeNamesTheField) {
  GpsFix f = goodFix();
  f.latitude_deg = 123.0;
  std::string why;
  EXPECT_FALSE(f.valid(&why));
  EXPECT_NE(why.find("latitude_deg"), std::string::npos) << why;
  EXPECT_NE(why.find("123"), std::string::npos) << why;
}

TEST(Messages, GpsFixRejectsNanSpeedAndBadCourse) {
  GpsFix f = goodFix();
  f.speed_over_ground_mps = std::numeric_limits<double>::quiet_NaN();
  std::string why;
  EXPECT_FALSE(f.valid(&why));
  EXPECT_NE(why.find("speed_over_ground_mps"), std::string::npos) << why;
  f = goodFix();
  f.course_over_ground_deg = 360.0;
  EXPECT_FALSE(f.valid(&why));
  EXPECT_NE(why.find("course_over_ground_deg"), std::string::npos) << why;
  f = goodFix();
  f.quality = GpsQuality::kNoFix;
  EXPECT_FALSE(f.valid(&why));
}

TEST(Messages, ImuSampleRejectsNonFiniteAndAbsurdRates) {
  ImuSample s;
  s.t_ns = 1;
  s.accel_mps2 = {0.0, 0.0, 9.81};
  EXPECT_TRUE(s.valid());
  s.gyro_radps.x() = std::numeric_limits<double>::infinity();
  std::string why;
  EXPECT_FALSE(s.valid(&why));
  EXPECT_NE(why.find("gyro_radps"), std::string::npos) << why;
  s.gyro_radps = {0.0, 100.0, 0.0};
  EXPECT_FALSE(s.valid(&why));
  s.gyro_radps.setZero();
  s.t_ns = -5;
  EXPECT_FALSE(s.valid(&why));
  EXPECT_NE(why.find("t_ns"), std::string::npos) << why;
}

TEST(Messages, CameraFrameNeedsAn8BitImage) {
  CameraFrame f;
  f.t_ns = 5;
  std::string why;
  EXPECT_FALSE(f.valid(&why));
  EXPECT_NE(why.find("empty"), std::string::npos) << why;
  f.image = cv::Mat(600, 800, CV_32FC1, cv::Scalar(0));
  EXPECT_FALSE(f.valid(&why));
  f.image = cv::Mat(600, 800, CV_8UC1, cv::Scalar(0));
  EXPECT_TRUE(f.valid(&why)) << why;
}

TEST(Messages, PoseEstimateRejectsReflectionsAndBadInlierCounts) {
  PoseEstimate p;
  p.t_ns = 1;
  EXPECT_TRUE(p.valid());
  p.T_world_cam.linear() = Eigen::Vector3d(1, 1, -1).asDiagonal();
  std::string why;
  EXPECT_FALSE(p.valid(&why));
  EXPECT_NE(why.find("det"), std::string::npos) << why;
  p.T_world_cam.setIdentity();
  p.quality.tracks = 3;
  p.quality.inliers = 4;
  EXPECT_FALSE(p.valid(&why));
}

TEST(Messages, TimeConversionsRoundTrip) {
  EXPECT_EQ(secondsToNs(1.5), 1'500'000'000);
  EXPECT_EQ(secondsToNs(-0.25), -250'000'000);
  EXPECT_DOUBLE_EQ(nsToSeconds(2'500'000'000), 2.5);
  EXPECT_EQ(toString(TrackingStatus::kGpsAnchored), "gps_anchored");
}

}  // namespace
}  // namespace tamar
