// The shared front end and the dead-reckoning baseline on an analytic boat: constant or changing
// speed over ground, a steady turn, a crab angle, a side-looking camera, and a GPS outage.
#include <gtest/gtest.h>

#include <cmath>

#include "tamar/estimator/dead_reckoning.hpp"
#include "tamar/estimator/front_end.hpp"

namespace tamar {
namespace {
constexpr double kDeg = M_PI / 180.0;

/// Camera looking to port (body +y), image y down (body -z): R_body_cam.
Eigen::Matrix3d R_body_cam() {
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  return R;
}

Eigen::Matrix3d yaw(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

struct Boat {
  double psi0_rad = 20.0 * kDeg;     ///< heading of body x at t = 0 (ENU, from east)
  double yaw_rate_radps = 0.01;
  double crab_rad = 5.0 * kDeg;      ///< course minus heading
  double speed_mps = 3.0;
  double speed_after_mps = 3.0;      ///< speed over ground from t_change_s on
  double t_change_s = 1e9;
  double duration_s = 40.0;
  double gps_off_s = 15.0;           ///< GPS invalid from here to the end
  bool give_initial_attitude = false;
};

struct Result {
  std::vector<PoseEstimate> poses;
  std::vector<Eigen::Vector3d> truth;  ///< camera position at each frame
  DeadReckoningStats stats;
  FrontEndStats fe;
};

/// Sails the boat and feeds IMU (200 Hz), GPS (5 Hz) and frames (15 Hz) in time order.
Result sail(const Boat& b) {
  DeadReckoningOptions o;
  o.front_end.orientation.R_cam_imu = R_body_cam().transpose();  // imu = body
  if (b.give_initial_attitude) o.front_end.R_world_imu_initial = yaw(b.psi0_rad);
  // A noise-free steady turn looks still to the bias detector (constant rate, constant specific
  // force): it would take the turn rate for a bias. Bias is tested on its own below.
  o.front_end.estimate_gyro_bias = false;
  DeadReckoning dr(o);
  Result r;
  const double dt = 1.0 / 600.0;  // integration step; sensors at multiples of it
  Eigen::Vector3d p(0, 0, 1.5);
  const cv::Mat image(8, 8, CV_8UC1, cv::Scalar(0));
  for (int k = 0; k * dt <= b.duration_s; ++k) {
    const double t = k * dt;
    const double psi = b.psi0_rad + b.yaw_rate_radps * t;
    const double v = t < b.t_change_s ? b.speed_mps : b.speed_after_mps;
    const TimeNs t_ns = secondsToNs(t);
    if (k % 3 == 0) {
      ImuSample s;
      s.t_ns = t_ns;
      s.gyro_radps = Eigen::Vector3d(0, 0, b.yaw_rate_radps);
      s.accel_mps2 = Eigen::Vector3d(0, 0, 9.81);
      dr.addImu(s);
    }
    if (k % 120 == 0) {
      GpsFix f;
      f.t_ns = t_ns;
      f.fix_valid = t < b.gps_off_s;
      f.quality = f.fix_valid ? GpsQuality::kGps : GpsQuality::kNoFix;
      f.speed_over_ground_mps = v;
      f.course_over_ground_deg = std::fmod(90.0 - (psi + b.crab_rad) / kDeg + 720.0, 360.0);
      f.hdop = 1.0;
      f.satellites = 9;
      dr.addGps(f, p);
    }
    if (k % 40 == 0) {
      CameraFrame fr;
      fr.t_ns = t_ns;
      fr.image = image;
      r.poses.push_back(dr.addFrame(fr));
      r.truth.push_back(p);
    }
    p += Eigen::Vector3d(std::cos(psi + b.crab_rad), std::sin(psi + b.crab_rad), 0.0) * v * dt;
  }
  r.stats = dr.stats();
  r.fe = dr.frontEnd().stats();
  return r;
}

TEST(FrontEnd, AttitudeFromGravityAtTheFirstSample) {
  FrontEnd fe;
  ImuSample s;
  s.t_ns = 1000;
  const Eigen::Matrix3d R_true = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                                 Eigen::AngleAxisd(-0.05, Eigen::Vector3d::UnitY()).toRotationMatrix();
  s.accel_mps2 = R_true.transpose() * Eigen::Vector3d(0, 0, 9.81);  // specific force in imu
  ASSERT_TRUE(fe.addImu(s));
  EXPECT_FALSE(fe.ready());  // no heading yet
  const auto R = fe.integrator().orientationAt(1000);
  ASSERT_TRUE(R);
  EXPECT_LT((*R * s.accel_mps2.normalized() - Eigen::Vector3d::UnitZ()).norm(), 1e-9);
}

TEST(FrontEnd, AlignsHeadingToTheGpsCourseAndMeasuresCrabAndSpeed) {
  Boat b;
  b.gps_off_s = 1e9;
  b.duration_s = 5.0;
  FrontEndOptions o;
  o.orientation.R_cam_imu = R_body_cam().transpose();
  FrontEnd fe(o);
  // Heading from the first moving fix (assumed along the course: the crab is 0 at alignment).
  ImuSample s;
  s.accel_mps2 = Eigen::Vector3d(0, 0, 9.81);
  for (int i = 0; i <= 300; ++i) {
    s.t_ns = secondsToNs(i * 0.005);
    fe.addImu(s);
  }
  GpsFix f;
  f.t_ns = secondsToNs(1.0);
  f.fix_valid = true;
  f.quality = GpsQuality::kGps;
  f.hdop = 1.0;
  f.satellites = 8;
  f.speed_over_ground_mps = 2.0;
  f.course_over_ground_deg = 30.0;  // ENU heading 60 deg
  const GpsUpdate u = fe.addGps(f, Eigen::Vector3d(1, 2, 0));
  EXPECT_TRUE(u.valid);
  EXPECT_TRUE(u.heading_aligned);
  ASSERT_TRUE(fe.ready());
  const auto R = fe.cameraOrientationAt(f.t_ns);
  ASSERT_TRUE(R);
  // The optical axis looks to port: heading + 90 deg.
  EXPECT_NEAR(wrapAngleRad(*opticalAxisHeadingRad(*R) - 150.0 * kDeg), 0.0, 1e-6);
  // Crab against the optical axis: course - (heading + 90) = -90 deg; speed = the mean of the last fixes.
  ASSERT_TRUE(fe.crabRad());
  EXPECT_NEAR(*fe.crabRad(), -90.0 * kDeg, 1e-6);
  f.t_ns = secondsToNs(1.2);
  f.speed_over_ground_mps = 3.0;
  f.course_over_ground_deg = 40.0;  // 10 deg of crab (the gyro says the boat did not turn)
  EXPECT_FALSE(fe.addGps(f, Eigen::Vector3d(1, 2, 0)).heading_aligned);
  EXPECT_NEAR(fe.speedOverGroundMps(), 2.5, 1e-12);
  EXPECT_NEAR(*fe.crabRad(), -95.0 * kDeg, 1e-6);
  EXPECT_TRUE(fe.gpsPositionAt(f.t_ns));
  f.t_ns = secondsToNs(1.4);
  f.fix_valid = false;
  fe.addGps(f, Eigen::Vector3d::Zero());
  EXPECT_FALSE(fe.gpsPositionAt(f.t_ns));  // the outage began
  EXPECT_EQ(fe.stats().gps_invalid, 1u);
  f.t_ns = secondsToNs(1.3);
  EXPECT_FALSE(fe.addGps(f, Eigen::Vector3d::Zero()).accepted);
  EXPECT_EQ(fe.stats().gps_out_of_order, 1u);
}

TEST(FrontEnd, MeasuresTheGyroBiasWhileStill) {
  FrontEnd fe;
  ImuSample s;
  s.accel_mps2 = Eigen::Vector3d(0, 0, 9.81);
  s.gyro_radps = Eigen::Vector3d(2e-5, -1e-5, 3e-5);  // a tactical-grade turn-on bias, ~6 deg/h
  for (int i = 0; i <= 300; ++i) {
    s.t_ns = secondsToNs(i * 0.005);
    fe.addImu(s);
  }
  EXPECT_GE(fe.stats().bias_updates, 1u);
  EXPECT_LT((fe.gyroBias() - s.gyro_radps).norm(), 1e-12);
  s.t_ns = 0;
  EXPECT_FALSE(fe.addImu(s));
  EXPECT_EQ(fe.stats().imu_out_of_order, 1u);
}

TEST(FrontEnd, MotionPriorStepsAlongHeadingPlusCrabAtTheSpeedOverGround) {
  Boat b;
  b.give_initial_attitude = true;
  b.gps_off_s = 1e9;
  b.duration_s = 3.0;
  const Result r = sail(b);  // everything anchored
  for (const auto& p : r.poses) ASSERT_EQ(p.status, TrackingStatus::kGpsAnchored);
  // The prediction itself, from a known state.
  FrontEndOptions o;
  o.orientation.R_cam_imu = R_body_cam().transpose();
  o.R_world_imu_initial = yaw(0.0);
  FrontEnd fe(o);
  ImuSample s;
  s.accel_mps2 = Eigen::Vector3d(0, 0, 9.81);
  for (int i = 0; i <= 150; ++i) {
    s.t_ns = secondsToNs(i * 0.01);
    fe.addImu(s);
  }
  GpsFix f;
  f.t_ns = secondsToNs(0.9);
  f.fix_valid = true;
  f.quality = GpsQuality::kGps;
  f.hdop = 1.0;
  f.satellites = 8;
  f.speed_over_ground_mps = 2.0;
  f.course_over_ground_deg = 90.0 - 7.0;  // 7 deg left of the bow (east)
  fe.addGps(f, Eigen::Vector3d(0, 0, 0.7));
  ASSERT_TRUE(fe.anchor(f.t_ns));  // remembers z = 0.7
  MotionPriorInput in;
  in.p_prev_cam_in_world = Eigen::Vector3d(10, 0, 3.0);
  in.t_prev_ns = secondsToNs(0.9);
  in.t_ns = secondsToNs(1.4);
  in.R_world_cam = *fe.cameraOrientationAt(in.t_ns);
  const MotionPrior m = fe.predict(in);
  ASSERT_TRUE(m.v_dir_world);
  EXPECT_TRUE(m.height_held);
  EXPECT_NEAR(m.p_pred_cam_in_world.x(), 10.0 + std::cos(7 * kDeg), 1e-9);
  EXPECT_NEAR(m.p_pred_cam_in_world.y(), std::sin(7 * kDeg), 1e-9);
  EXPECT_NEAR(m.p_pred_cam_in_world.z(), 0.7, 1e-12);
}

double finalError(const Result& r) { return (r.poses.back().T_world_cam.translation() - r.truth.back()).head<2>().norm(); }

TEST(DeadReckoning, CarriesASteadyTurnWithCrabThroughTheOutage) {
  Boat b;  // 25 s outage, 75 m at 3 m/s, turning 0.01 rad/s, 5 deg of crab
  const Result r = sail(b);
  EXPECT_EQ(r.poses.back().status, TrackingStatus::kTracking);
  EXPECT_LT(finalError(r), 0.3);  // the world is kind: dead reckoning is right
  // Without its crab angle the direction would be 5 deg off: 75 m * sin 5 deg = 6.5 m.
  EXPECT_GT(r.stats.frames, 500u);
}

TEST(DeadReckoning, ThrottleChangeInTheOutageIsMissed) {
  Boat b;
  b.speed_after_mps = 2.0;  // slows 10 s into the outage: 15 s at 1 m/s less
  b.t_change_s = 25.0;
  const Result r = sail(b);
  EXPECT_NEAR(finalError(r), 15.0, 1.0);
}

TEST(DeadReckoning, AlignsFromGpsWhenNoAttitudeIsGiven) {
  Boat b;
  b.crab_rad = 0.0;  // the alignment assumes the bow points along the course
  const Result r = sail(b);
  EXPECT_EQ(r.poses.front().status, TrackingStatus::kGpsAnchored);  // aligned by the fix at t = 0
  EXPECT_LT(finalError(r), 0.5);
}

TEST(DeadReckoning, RefusesOutOfOrderFramesAndReanchors) {
  DeadReckoningOptions o;
  o.front_end.R_world_imu_initial = Eigen::Matrix3d::Identity();
  DeadReckoning dr(o);
  ImuSample s;
  s.accel_mps2 = Eigen::Vector3d(0, 0, 9.81);
  CameraFrame fr;
  fr.image = cv::Mat(4, 4, CV_8UC1, cv::Scalar(0));
  GpsFix f;
  f.quality = GpsQuality::kGps;
  f.hdop = 1.0;
  f.satellites = 8;
  f.speed_over_ground_mps = 1.0;
  f.course_over_ground_deg = 0.0;  // north
  for (int i = 0; i <= 400; ++i) {
    s.t_ns = secondsToNs(i * 0.01);
    dr.addImu(s);
    if (i % 20 == 0) {
      f.t_ns = s.t_ns;
      f.fix_valid = i < 100 || i >= 300;
      dr.addGps(f, Eigen::Vector3d(0, i * 0.01, 0));
    }
    if (i % 10 == 5) {
      fr.t_ns = s.t_ns;
      dr.addFrame(fr);
    }
  }
  EXPECT_EQ(dr.stats().reanchors, 1u);
  EXPECT_LT(dr.stats().last_reanchor_jump_m, 0.3);
  fr.t_ns = secondsToNs(1.0);
  EXPECT_EQ(dr.addFrame(fr).status, TrackingStatus::kLost);
  EXPECT_EQ(dr.stats().bad_frames, 1u);
  EXPECT_EQ(dr.name(), "deadreckoning");
}

TEST(DeadReckoning, IdenticalForIdenticalInput) {
  Boat b;
  b.t_change_s = 20.0;
  b.speed_after_mps = 3.6;
  const Result r1 = sail(b), r2 = sail(b);
  ASSERT_EQ(r1.poses.size(), r2.poses.size());
  for (std::size_t i = 0; i < r1.poses.size(); ++i)
    ASSERT_EQ(r1.poses[i].T_world_cam.translation(), r2.poses[i].T_world_cam.translation());
}

}  // namespace
}  // namespace tamar
