// The shared front end and the dead-reckoning baseline on an analytic boat: constant or changing
// speed over ground, a steady turn, a crab angle, a side-looking camera, and a GPS outage.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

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
      // Gravity and the turn's centripetal acceleration w x v (body = imu; v at the crab angle).
      const Eigen::Vector3d v_body(v * std::cos(b.crab_rad), v * std::sin(b.crab_rad), 0.0);
      s.accel_mps2 = Eigen::Vector3d(0, 0, 9.81) + s.gyro_radps.cross(v_body);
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

// Roll and pitch held to gravity (FrontEndOptions::gravity_time_constant_s). The IMU is fed at
// 250 Hz from an analytic attitude: the boat rolls and pitches in waves about a fixed heading (or
// turns steadily), the gyro reads the body rate plus a bias, the accelerometer the specific force.
struct TiltRun {
  double tilt_error_deg = 0.0;     ///< angle between the estimated and the true vertical, at the end
  double heading_error_deg = 0.0;  ///< of body x, at the end
  Eigen::Vector3d tilt_bias = Eigen::Vector3d::Zero();
  FrontEndStats stats;
};

struct TiltCase {
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();
  double roll_amplitude_rad = 3.0 * kDeg, pitch_amplitude_rad = 1.5 * kDeg;  // waves, 3.1 s and 2.3 s
  double yaw_rate_radps = 0.0;
  double speed_mps = 3.0;          ///< along body x
  bool gps = true;                 ///< fixes (5 Hz) give the speed over ground
  double duration_s = 120.0;
  double time_constant_s = 20.0;   ///< 0: eq. 1 alone
  double slam_every_s = 0.0;       ///< > 0: a 2 g sample this often
  double surge_mps2 = 0.0;         ///< > 0: leaves the quay, from rest to speed_mps at this rate
};

double speedAt(const TiltCase& c, double t) { return c.surge_mps2 > 0.0 ? std::min(c.speed_mps, c.surge_mps2 * t) : c.speed_mps; }

Eigen::Matrix3d waveAttitude(const TiltCase& c, double t) {
  return yaw(0.3 + c.yaw_rate_radps * t) *
         Eigen::AngleAxisd(c.pitch_amplitude_rad * std::sin(2 * M_PI * t / 2.3), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(c.roll_amplitude_rad * std::sin(2 * M_PI * t / 3.1), Eigen::Vector3d::UnitX());
}

TiltRun sailTilt(const TiltCase& c) {
  FrontEndOptions o;
  o.R_world_imu_initial = waveAttitude(c, 0.0);
  o.estimate_gyro_bias = false;  // the bias detector is tested on its own above
  o.gravity_time_constant_s = c.time_constant_s;
  FrontEnd fe(o);
  const double dt = 1.0 / 250.0, h = 1e-5;
  const int n = static_cast<int>(c.duration_s / dt);
  for (int k = 0; k <= n; ++k) {
    const double t = k * dt;
    const Eigen::Matrix3d R = waveAttitude(c, t);
    const Eigen::AngleAxisd d(waveAttitude(c, t - h).transpose() * waveAttitude(c, t + h));
    ImuSample s;
    s.t_ns = secondsToNs(t);
    const Eigen::Vector3d w_true = d.angle() * d.axis() / (2 * h);
    s.gyro_radps = w_true + c.gyro_bias_radps;
    // Gravity, and the turn's a = w x v at the speed along body x (level: the waves' small tilt of v ignored).
    const double v = speedAt(c, t), surge = c.surge_mps2 > 0.0 && v < c.speed_mps ? c.surge_mps2 : 0.0;
    const Eigen::Vector3d x_level = Eigen::Vector3d(R(0, 0), R(1, 0), 0.0).normalized();
    const Eigen::Vector3d a_world = Eigen::Vector3d::UnitZ().cross(x_level) * c.yaw_rate_radps * v + x_level * surge;
    s.accel_mps2 = R.transpose() * (Eigen::Vector3d(0, 0, 9.81) + a_world);
    if (c.slam_every_s > 0.0 && k % static_cast<int>(c.slam_every_s / dt) == 1) s.accel_mps2 *= 2.0;
    fe.addImu(s);
    if (c.gps && k % 50 == 0) {
      GpsFix f;
      f.t_ns = s.t_ns;
      f.fix_valid = true;
      f.quality = GpsQuality::kGps;
      f.hdop = 1.0;
      f.satellites = 9;
      f.speed_over_ground_mps = speedAt(c, t);
      const Eigen::Vector3d x = R.col(0);
      f.course_over_ground_deg = std::fmod(90.0 - std::atan2(x.y(), x.x()) / kDeg + 720.0, 360.0);
      fe.addGps(f, Eigen::Vector3d::Zero());
    }
  }
  TiltRun r;
  const Eigen::Matrix3d R_true = waveAttitude(c, n * dt);
  const Eigen::Matrix3d R_est = *fe.integrator().orientationAt(secondsToNs(n * dt));
  const Eigen::Vector3d up_true = R_true.transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_est = R_est.transpose() * Eigen::Vector3d::UnitZ();
  r.tilt_error_deg = std::acos(std::clamp(up_true.dot(up_est), -1.0, 1.0)) / kDeg;
  const Eigen::Vector3d x_true = R_true.col(0), x_est = R_est.col(0);
  r.heading_error_deg = wrapAngleRad(std::atan2(x_est.y(), x_est.x()) - std::atan2(x_true.y(), x_true.x())) / kDeg;
  r.tilt_bias = fe.tiltBias();
  r.stats = fe.stats();
  return r;
}

TEST(FrontEnd, GravityHoldsRollAndPitchAgainstAGyroBias) {
  TiltCase c;
  c.gyro_bias_radps = Eigen::Vector3d(5e-4, -4e-4, 0.0);  // a MEMS turn-on bias (sim: 5e-4 per axis), no hold
  c.time_constant_s = 0.0;
  const TiltRun off = sailTilt(c);
  c.time_constant_s = 20.0;
  const TiltRun on = sailTilt(c);
  std::printf("tilt after %.0f s: %.2f deg with eq. 1 alone, %.3f deg held to gravity; bias learned [%.2e %.2e %.2e]\n",
              c.duration_s, off.tilt_error_deg, on.tilt_error_deg, on.tilt_bias.x(), on.tilt_bias.y(), on.tilt_bias.z());
  EXPECT_GT(off.tilt_error_deg, 3.0);  // |b| t = 6.4e-4 x 120 s = 4.4 deg
  EXPECT_LT(on.tilt_error_deg, 0.25);
  EXPECT_LT((on.tilt_bias - c.gyro_bias_radps).head<2>().norm(), 0.3 * c.gyro_bias_radps.norm());
  EXPECT_EQ(on.stats.tilt_samples_rejected, 0u);
}

TEST(FrontEnd, GravityLeavesTheHeadingToTheGyro) {
  TiltCase c;
  c.gyro_bias_radps = Eigen::Vector3d(5e-4, -4e-4, 5e-4);
  c.duration_s = 60.0;
  const TiltRun on = sailTilt(c);
  // The vertical gives no heading: the yaw bias drifts the heading as it would alone, 5e-4 x 60 s.
  EXPECT_NEAR(on.heading_error_deg, 5e-4 * 60.0 / kDeg, 0.1);
  EXPECT_LT(on.tilt_error_deg, 0.6);  // still learning the roll and pitch bias (|b| x 20 s = 0.73 deg before it)
}

TEST(FrontEnd, GravityTakesTheTurnOutOfTheSpecificForce) {
  TiltCase c;
  c.yaw_rate_radps = 0.05;  // 3 m/s on a 60 m radius: 0.15 m/s^2, a 0.88 deg lean of the specific force
  c.roll_amplitude_rad = c.pitch_amplitude_rad = 0.0;
  c.duration_s = 100.0;
  const TiltRun with_sog = sailTilt(c);
  c.gps = false;  // no speed over ground: the turn is taken for a tilt
  const TiltRun without = sailTilt(c);
  std::printf("steady turn: tilt %.3f deg with the speed over ground, %.3f deg without\n", with_sog.tilt_error_deg,
              without.tilt_error_deg);
  EXPECT_LT(with_sog.tilt_error_deg, 0.05);
  EXPECT_GT(without.tilt_error_deg, 0.6);
}

TEST(FrontEnd, GravityIgnoresSlamsAndRejectsBadTimeConstants) {
  TiltCase c;
  c.gyro_bias_radps = Eigen::Vector3d(5e-4, -4e-4, 0.0);
  c.slam_every_s = 0.5;
  const TiltRun r = sailTilt(c);
  EXPECT_NEAR(static_cast<double>(r.stats.tilt_samples_rejected), c.duration_s / c.slam_every_s, 2.0);
  EXPECT_LT(r.tilt_error_deg, 0.25);
  for (double bad : {-1.0, 0.5, 1e5}) {
    FrontEndOptions o;
    o.gravity_time_constant_s = bad;
    EXPECT_THROW(o.validate(), std::invalid_argument) << bad;
  }
  FrontEndOptions o;
  o.gravity_max_deviation_mps2 = 0.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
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
