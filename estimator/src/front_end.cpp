#include "tamar/estimator/front_end.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace tamar {
namespace {
constexpr double kDeg = M_PI / 180.0;
constexpr double kGravityMps2 = 9.81;
}  // namespace

void FrontEndOptions::validate() const {
  auto bad = [](const std::string& f, const std::string& why) {
    throw std::invalid_argument("FrontEndOptions." + f + " " + why);
  };
  orientation.validate();
  if (R_world_imu_initial && std::abs(R_world_imu_initial->determinant() - 1.0) > 1e-6)
    bad("R_world_imu_initial", "must be a rotation (det +1)");
  if (std::abs(R_body_imu.determinant() - 1.0) > 1e-6) bad("R_body_imu", "must be a rotation (det +1)");
  if (!(min_heading_speed_mps >= 0.0)) bad("min_heading_speed_mps", "must be >= 0");
  if (!(gps_timeout_s > 0.0)) bad("gps_timeout_s", "must be > 0");
  if (velocity_smoothing_fixes < 1) bad("velocity_smoothing_fixes", "must be >= 1");
  if (gps_smoothing_fixes < 1 || gps_smoothing_fixes > 30) bad("gps_smoothing_fixes", "must be in [1, 30]");
  if (!(gps_smoothing_window_s >= 0.0)) bad("gps_smoothing_window_s", "must be >= 0");
  if (!(static_window_s > 0.0)) bad("static_window_s", "must be > 0");
  if (!(static_gyro_std_radps > 0.0)) bad("static_gyro_std_radps", "must be > 0");
  if (!(static_accel_std_mps2 > 0.0)) bad("static_accel_std_mps2", "must be > 0");
  if (!(gravity_time_constant_s == 0.0 || (gravity_time_constant_s >= 1.0 && gravity_time_constant_s <= 1e4)))
    bad("gravity_time_constant_s", "must be 0 (off) or in [1, 1e4] s");
  if (!(gravity_max_deviation_mps2 > 0.0 && gravity_max_deviation_mps2 <= kGravityMps2))
    bad("gravity_max_deviation_mps2", "must be in (0, 9.81]");
}

FrontEnd::FrontEnd(FrontEndOptions options)
    : options_((options.validate(), std::move(options))), integrator_(options_.orientation) {}

bool FrontEnd::addImu(const ImuSample& s) {
  if (s.frame != ImuFrame::kImuBody)
    throw std::invalid_argument("FrontEnd::addImu: sample in the raw SiIMU02 frame; apply M upstream");
  if (!s.valid()) {
    ++stats_.invalid_imu;
    return false;
  }
  if (s.t_ns <= last_imu_t_) {
    ++stats_.imu_out_of_order;
    return false;
  }
  const double dt_s = last_imu_t_ < 0 ? 0.0 : nsToSeconds(s.t_ns - last_imu_t_);
  last_imu_t_ = s.t_ns;
  if (!attitude_set_) {
    Eigen::Matrix3d R0;
    if (options_.R_world_imu_initial) {
      R0 = *options_.R_world_imu_initial;
      heading_aligned_ = true;
    } else {
      // Roll and pitch from gravity: the specific force of a static IMU points up (world +z).
      const Eigen::Vector3d a = s.accel_mps2.norm() > 1.0 ? s.accel_mps2.normalized() : Eigen::Vector3d::UnitZ();
      R0 = Eigen::Quaterniond::FromTwoVectors(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    }
    integrator_.setInitialOrientation(R0);
    attitude_set_ = true;
  }
  const bool tilt = options_.gravity_time_constant_s > 0.0 && !integrator_.empty() && dt_s > 0.0 &&
                    dt_s <= options_.orientation.max_gap_s;
  integrator_.integrate(s, tilt ? tiltCorrection(s, dt_s) : Eigen::Vector3d::Zero());
  if (options_.estimate_gyro_bias) updateBias(s);
  return true;
}

void FrontEnd::updateBias(const ImuSample& s) {
  static_window_.push_back(s);
  const TimeNs span = secondsToNs(options_.static_window_s);
  while (!static_window_.empty() && static_window_.front().t_ns < s.t_ns - span) static_window_.pop_front();
  if (static_window_.size() < 10 || s.t_ns - static_window_.front().t_ns < span * 9 / 10) return;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double an = 0.0;
  for (const auto& x : static_window_) {
    mean += x.gyro_radps;
    an += x.accel_mps2.norm();
  }
  const double n = static_cast<double>(static_window_.size());
  mean /= n;
  an /= n;
  Eigen::Vector3d var = Eigen::Vector3d::Zero();
  double avar = 0.0;
  for (const auto& x : static_window_) {
    var += (x.gyro_radps - mean).cwiseAbs2();
    avar += (x.accel_mps2.norm() - an) * (x.accel_mps2.norm() - an);
  }
  const double gstd = std::sqrt(var.maxCoeff() / n), astd = std::sqrt(avar / n);
  if (gstd < options_.static_gyro_std_radps && astd < options_.static_accel_std_mps2 &&
      mean.norm() < 0.2 /* MEMS biases reach ~0.1 rad/s; more is a slow turn, not bias */) {
    integrator_.setGyroBias(mean);
    tilt_bias_radps_.setZero();  // the bias measured while still is the whole of it
    ++stats_.bias_updates;
    static_window_.clear();  // the next estimate uses fresh samples
  }
}

// The explicit complementary filter of Mahony, Hamel and Pflimlin (IEEE TAC 2008), its rate form:
// e = up_measured x up_predicted (imu frame), rate correction k_P e - b, db/dt = -k_I e.
// Written here because no Debian package offers an attitude filter on top of our integrator.
Eigen::Vector3d FrontEnd::tiltCorrection(const ImuSample& s, double dt_s) {
  const Eigen::Matrix3d R_world_imu = integrator_.lastOrientation();
  // The boat's own acceleration: a turn's a = w x v, v the mean speed over ground along body x.
  // The surge is left in (the fixes' change of speed made it worse: docs/estimator.md).
  const Eigen::Vector3d w_imu = s.gyro_radps - integrator_.gyroBias() - tilt_bias_radps_;
  const Eigen::Vector3d v_imu = options_.R_body_imu.transpose() * Eigen::Vector3d(sog_mps_mean_, 0.0, 0.0);
  const Eigen::Vector3d f_imu = s.accel_mps2 - w_imu.cross(v_imu);
  if (std::abs(f_imu.norm() - kGravityMps2) > options_.gravity_max_deviation_mps2) {
    ++stats_.tilt_samples_rejected;
    return -tilt_bias_radps_;
  }
  const Eigen::Vector3d up_predicted = R_world_imu.transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d e = f_imu.normalized().cross(up_predicted);
  const double k_p = 1.0 / options_.gravity_time_constant_s, k_i = 0.25 * k_p * k_p;
  tilt_bias_radps_ -= k_i * e * dt_s;
  return k_p * e - tilt_bias_radps_;
}

bool FrontEnd::alignHeading(const GpsFix& fix) {
  if (heading_aligned_ || !attitude_set_ || fix.speed_over_ground_mps < options_.min_heading_speed_mps) return false;
  const auto R = integrator_.orientationAt(integrator_.lastTime());
  if (!R) return false;
  const Eigen::Vector3d x_body = *R * options_.R_body_imu.transpose() * Eigen::Vector3d::UnitX();
  if (std::hypot(x_body.x(), x_body.y()) < 0.3) return false;  // body x near vertical: no heading
  const double heading = std::atan2(x_body.y(), x_body.x());  // ENU, from east, counter-clockwise
  const double wanted = (90.0 - fix.course_over_ground_deg) * kDeg;
  integrator_.rotateWorld(Eigen::AngleAxisd(wanted - heading, Eigen::Vector3d::UnitZ()).toRotationMatrix());
  heading_aligned_ = true;
  return true;
}

GpsUpdate FrontEnd::addGps(const GpsFix& fix, const Eigen::Vector3d& p) {
  GpsUpdate u;
  if (fix.t_ns < last_gps_t_) {
    ++stats_.gps_out_of_order;
    return u;
  }
  u.accepted = true;
  last_gps_t_ = fix.t_ns;
  if (!fix.fix_valid || !fix.valid() || !p.allFinite()) {
    ++stats_.gps_invalid;
    gps_valid_ = false;  // the outage begins
    return u;
  }
  u.valid = true;
  u.heading_aligned = alignHeading(fix);
  fixes_.push_back({fix.t_ns, p});
  while (fixes_.size() > static_cast<std::size_t>(options_.gps_smoothing_fixes)) fixes_.pop_front();
  gps_valid_ = true;
  // The scale of the outage (paper: the last reading; beyond it, the mean of the last fixes).
  sog_mps_.push_back(fix.speed_over_ground_mps);
  while (sog_mps_.size() > static_cast<std::size_t>(options_.velocity_smoothing_fixes)) sog_mps_.pop_front();
  sog_mps_mean_ = 0.0;
  for (double v : sog_mps_) sog_mps_mean_ += v;
  sog_mps_mean_ /= static_cast<double>(sog_mps_.size());
  gps_velocity_world_ = tamar::gpsVelocityWorld(fix, options_.min_heading_speed_mps);
  if (heading_aligned_ && gps_velocity_world_.norm() > 0.0) {
    if (const auto R = integrator_.cameraOrientationAt(fix.t_ns)) {
      if (const auto h = opticalAxisHeadingRad(*R)) {
        crab_rad_.push_back(wrapAngleRad(std::atan2(gps_velocity_world_.y(), gps_velocity_world_.x()) - *h));
        while (crab_rad_.size() > static_cast<std::size_t>(options_.velocity_smoothing_fixes)) crab_rad_.pop_front();
      }
    }
  }
  return u;
}

std::optional<Eigen::Vector3d> FrontEnd::gpsPositionAt(TimeNs t) const {
  if (!gps_valid_) return std::nullopt;
  return gpsAnchorPosition(fixes_, gps_velocity_world_, t, options_.gps_timeout_s, options_.gps_smoothing_window_s);
}

std::optional<Eigen::Vector3d> FrontEnd::anchor(TimeNs t) {
  auto p = gpsPositionAt(t);
  if (p) z_anchor_m_ = p->z();
  return p;
}

std::optional<double> FrontEnd::crabRad() const {
  if (crab_rad_.empty()) return std::nullopt;
  return circularMeanRad(crab_rad_);
}

MotionPrior FrontEnd::predict(const MotionPriorInput& in) {
  // Beyond the paper: the direction of travel is the camera's heading from the gyro plus the crab
  // angle (GPS course minus heading) averaged over the last fixes, frozen when the GPS is lost.
  // Fallback (no crab angle yet, or a near-vertical optical axis): the last anchored GPS course
  // turned by the yaw of the camera's rotation since then.
  if (in.prev_gps_anchored && gps_velocity_world_.norm() > 0.0) {
    v_dir_anchor_ = gps_velocity_world_.normalized();
    R_world_cam_at_anchor_ = in.R_world_cam;
  }
  const auto heading = opticalAxisHeadingRad(in.R_world_cam);
  if (!crab_rad_.empty() && heading) {
    const double a = *heading + circularMeanRad(crab_rad_);
    v_dir_world_ = Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
  } else if (v_dir_anchor_) {
    // The yaw (about world z) of the camera's rotation since the anchor: the heading change.
    const Eigen::Matrix3d R_delta = in.R_world_cam * R_world_cam_at_anchor_.transpose();
    const double dyaw = std::atan2(R_delta(1, 0), R_delta(0, 0));
    v_dir_world_ = Eigen::AngleAxisd(dyaw, Eigen::Vector3d::UnitZ()) * *v_dir_anchor_;
  }
  MotionPrior out;
  out.p_pred_cam_in_world = in.p_prev_cam_in_world;
  out.v_dir_world = v_dir_world_;
  if (v_dir_world_) out.p_pred_cam_in_world += *v_dir_world_ * sog_mps_mean_ * nsToSeconds(in.t_ns - in.t_prev_ns);
  if (in.hold_height && z_anchor_m_ && v_dir_world_) {
    out.p_pred_cam_in_world.z() = *z_anchor_m_;
    out.height_held = true;
  }
  return out;
}

}  // namespace tamar
