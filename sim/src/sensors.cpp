#include "tamar/sim/sensors.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "tamar/wire/nmea.hpp"

namespace tamar::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

void require(bool ok, const std::string& field, const char* why) {
  if (!ok) throw std::invalid_argument(field + ": " + why);
}

Eigen::Matrix3d rpy(const Eigen::Vector3d& rpy_rad) {
  return (Eigen::AngleAxisd(rpy_rad.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy_rad.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy_rad.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace

void Mounting::validate(const std::string& prefix) const {
  require(position_in_body_m.allFinite() && position_in_body_m.norm() < 20.0, prefix + ".position_in_body_m",
          "must be finite and within 20 m of the body origin");
  require(rpy_deg.allFinite() && rpy_deg.cwiseAbs().maxCoeff() <= 180.0, prefix + ".rpy_deg",
          "must be finite and within +-180");
}

Eigen::Matrix3d Mounting::rotation() const { return rpy(rpy_deg * kDeg); }

void ImuOptions::validate() const {
  timing.validate("imu");
  require(gyroscope_noise_density >= 0 && gyroscope_noise_density < 0.1, "imu.gyroscope_noise_density",
          "must be in [0, 0.1) rad/s/sqrt(Hz)");
  require(gyroscope_random_walk >= 0 && gyroscope_random_walk < 0.1, "imu.gyroscope_random_walk",
          "must be in [0, 0.1) rad/s^2/sqrt(Hz)");
  require(accelerometer_noise_density >= 0 && accelerometer_noise_density < 1.0, "imu.accelerometer_noise_density",
          "must be in [0, 1) m/s^2/sqrt(Hz)");
  require(accelerometer_random_walk >= 0 && accelerometer_random_walk < 1.0, "imu.accelerometer_random_walk",
          "must be in [0, 1) m/s^3/sqrt(Hz)");
  require(gyroscope_turn_on_bias_radps >= 0 && gyroscope_turn_on_bias_radps < 0.1, "imu.gyroscope_turn_on_bias_radps",
          "must be in [0, 0.1)");
  require(accelerometer_turn_on_bias_mps2 >= 0 && accelerometer_turn_on_bias_mps2 < 1.0,
          "imu.accelerometer_turn_on_bias_mps2", "must be in [0, 1)");
  require(scale_factor_ppm >= 0 && scale_factor_ppm < 1e5, "imu.scale_factor_ppm", "must be in [0, 1e5)");
  require(misalignment_rad >= 0 && misalignment_rad < 0.1, "imu.misalignment_rad", "must be in [0, 0.1)");
  mounting.validate("imu.mounting");
  require(legacy_log_rate_hz > 1 && legacy_log_rate_hz <= 1000, "imu.legacy_log_rate_hz", "must be in (1, 1000]");
  require(temperature_c > -40 && temperature_c < 85, "imu.temperature_c", "must be in (-40, 85)");
  require(resonator_hz >= 0 && resonator_hz < 1e6, "imu.resonator_hz", "must be in [0, 1e6)");
}

ImuOptions imuGrade(const std::string& grade) {
  ImuOptions o;  // siimu02
  if (grade == "siimu02") return o;
  if (grade != "mems") throw std::invalid_argument("imu.grade: '" + grade + "' is not siimu02 or mems");
  o.gyroscope_noise_density = 1.6968e-4;
  o.gyroscope_random_walk = 1.9393e-5;
  o.accelerometer_noise_density = 2.0e-3;
  o.accelerometer_random_walk = 3.0e-3;
  o.gyroscope_turn_on_bias_radps = 5e-4;
  o.accelerometer_turn_on_bias_mps2 = 0.02;
  o.scale_factor_ppm = 300.0;
  o.misalignment_rad = 5e-4;
  return o;
}

ImuModel::ImuModel(const ImuOptions& options, std::uint64_t seed) : o_(options), rng_(seed) {
  o_.validate();
  T_body_imu_.setIdentity();
  T_body_imu_.linear() = o_.mounting.rotation();
  T_body_imu_.translation() = o_.mounting.position_in_body_m;
  for (int i = 0; i < 3; ++i) {
    b_gyro_[i] = o_.gyroscope_turn_on_bias_radps * n_(rng_);
    b_accel_[i] = o_.accelerometer_turn_on_bias_mps2 * n_(rng_);
  }
  auto errorMatrix = [&]() {
    Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K(r, c) += r == c ? o_.scale_factor_ppm * 1e-6 * n_(rng_) : o_.misalignment_rad * n_(rng_);
    return K;
  };
  K_gyro_ = errorMatrix();
  K_accel_ = errorMatrix();
}

Eigen::Vector3d ImuModel::noise() { return Eigen::Vector3d(n_(rng_), n_(rng_), n_(rng_)); }

void ImuModel::truthAtMounting(const BoatState& truth, Eigen::Vector3d& gyro, Eigen::Vector3d& accel) const {
  const Eigen::Matrix3d R_imu_body = T_body_imu_.linear().transpose();
  gyro = R_imu_body * truth.omega_body_radps;
  accel = R_imu_body * truth.specificForceAtBodyPoint(T_body_imu_.translation());
}

wire::Siimu02Message ImuModel::measure(const BoatState& truth, std::uint16_t count) {
  Eigen::Vector3d gyro, accel;
  truthAtMounting(truth, gyro, accel);
  const double dt = last_t_ns_ < 0 ? 1.0 / o_.timing.rate_hz : std::max(1e-6, nsToSeconds(truth.t_ns - last_t_ns_));
  last_t_ns_ = truth.t_ns;
  // Bias random walk, then white noise (sim-models.md: n = sigma / sqrt(dt) w, b += sigma_b sqrt(dt) w').
  b_gyro_ += o_.gyroscope_random_walk * std::sqrt(dt) * noise();
  b_accel_ += o_.accelerometer_random_walk * std::sqrt(dt) * noise();
  const Eigen::Vector3d g_meas = K_gyro_ * gyro + b_gyro_ + o_.gyroscope_noise_density / std::sqrt(dt) * noise();
  const Eigen::Vector3d a_meas = K_accel_ * accel + b_accel_ + o_.accelerometer_noise_density / std::sqrt(dt) * noise();
  ImuSample s;
  s.t_ns = truth.t_ns;
  s.gyro_radps = g_meas;
  s.accel_mps2 = a_meas;
  s.frame = ImuFrame::kImuBody;
  wire::Siimu02Housekeeping hk;
  hk.temperature_c = {static_cast<float>(o_.temperature_c), static_cast<float>(o_.temperature_c),
                      static_cast<float>(o_.temperature_c)};
  hk.resonator_hz = {static_cast<float>(o_.resonator_hz), static_cast<float>(o_.resonator_hz),
                     static_cast<float>(o_.resonator_hz)};
  return wire::fromImuSample(s, count, hk);  // into the left-handed SiIMU02 axes (M^T), deg/s and g
}

void GpsOptions::validate() const {
  timing.validate("gps");
  require(horizontal_noise_m >= 0 && horizontal_noise_m < 100, "gps.horizontal_noise_m", "must be in [0, 100)");
  require(vertical_noise_m >= 0 && vertical_noise_m < 100, "gps.vertical_noise_m", "must be in [0, 100)");
  require(bias_random_walk_m >= 0 && bias_random_walk_m < 10, "gps.bias_random_walk_m", "must be in [0, 10)");
  require(bias_time_constant_s > 0.1 && bias_time_constant_s < 1e5, "gps.bias_time_constant_s",
          "must be in (0.1, 1e5)");
  require(latency_s >= 0 && latency_s < 2.0, "gps.latency_s", "must be in [0, 2)");
  require(speed_noise_mps >= 0 && speed_noise_mps < 10, "gps.speed_noise_mps", "must be in [0, 10)");
  require(hdop > 0 && hdop < 50, "gps.hdop", "must be in (0, 50)");
  require(satellites >= 4 && satellites <= 40, "gps.satellites", "must be in [4, 40]");
  antenna.validate("gps.antenna");
  require(dropout_rate_per_hour >= 0 && dropout_rate_per_hour < 3600, "gps.dropout_rate_per_hour",
          "must be in [0, 3600)");
  require(dropout_mean_length_s > 0 && dropout_mean_length_s < 3600, "gps.dropout_mean_length_s",
          "must be in (0, 3600)");
  wire::NmeaEncodeOptions n;
  n.talker = talker;
  n.geoid_separation_m = geoid_separation_m;
  try {
    n.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("gps.") + (talker.size() == 2 ? "geoid_separation_m" : "talker") + ": " +
                                e.what());
  }
}

void OutageOptions::validate() const {
  require(start_s >= 0, "outage.start_s", "must be >= 0");
  require(end_s > start_s, "outage.end_s", "must be > outage.start_s");
}

GpsModel::GpsModel(const GpsOptions& gps, const OutageOptions& outage, const wire::LocalTangentPlane& plane,
                   std::uint64_t seed)
    : o_(gps), outage_(outage), plane_(plane), rng_(seed) {
  o_.validate();
  outage_.validate();
}

GpsMeasurement GpsModel::measure(const BoatState& truth) {
  const double dt = last_t_ns_ < 0 ? 1.0 / o_.timing.rate_hz : nsToSeconds(truth.t_ns - last_t_ns_);
  last_t_ns_ = truth.t_ns;
  GpsMeasurement m;
  m.p_antenna_in_world_m = truth.T_world_body * o_.antenna.position_in_body_m;
  // Slowly varying bias (PX4's model): b += rw sqrt(dt) w - b / tau dt.
  for (int i = 0; i < 2; ++i)
    bias_[i] += o_.bias_random_walk_m * std::sqrt(dt) * n_(rng_) - bias_[i] / o_.bias_time_constant_s * dt;
  const double sigma_h = o_.horizontal_noise_m / std::sqrt(2.0);
  m.p_measured_in_world_m = m.p_antenna_in_world_m;
  m.p_measured_in_world_m.x() += bias_.x() + sigma_h * n_(rng_);
  m.p_measured_in_world_m.y() += bias_.y() + sigma_h * n_(rng_);
  m.p_measured_in_world_m.z() += o_.vertical_noise_m * n_(rng_);
  // Velocity of the antenna (rigid body), plus noise -> SOG and COG.
  const Eigen::Vector3d r_world = truth.T_world_body.linear() * o_.antenna.position_in_body_m;
  const Eigen::Vector3d omega_world = truth.T_world_body.linear() * truth.omega_body_radps;
  Eigen::Vector3d v = truth.v_body_in_world_mps + omega_world.cross(r_world);
  v.x() += o_.speed_noise_mps * n_(rng_);
  v.y() += o_.speed_noise_mps * n_(rng_);
  // Random dropouts: Poisson starts, exponential lengths (drawn every epoch for determinism).
  const double u_start = std::uniform_real_distribution<double>(0.0, 1.0)(rng_);
  const double len = std::exponential_distribution<double>(1.0 / o_.dropout_mean_length_s)(rng_);
  if (dropout_left_s_ > 0.0) {
    dropout_left_s_ -= dt;
  } else if (u_start < o_.dropout_rate_per_hour / 3600.0 * dt) {
    dropout_left_s_ = len;
  }
  m.in_random_dropout = dropout_left_s_ > 0.0;
  const double t_s = nsToSeconds(truth.t_ns);
  m.in_scheduled_outage = outage_.enabled && t_s >= outage_.start_s && t_s < outage_.end_s;

  GpsFix& f = m.fix;
  f.t_ns = truth.t_ns;
  f.fix_valid = !m.in_random_dropout && !m.in_scheduled_outage;
  f.quality = f.fix_valid ? GpsQuality::kGps : GpsQuality::kNoFix;
  const wire::GeodeticPoint g = plane_.toWgs84(m.p_measured_in_world_m);
  f.latitude_deg = g.latitude_deg;
  f.longitude_deg = g.longitude_deg;
  f.altitude_m = g.height_m;
  f.speed_over_ground_mps = v.head<2>().norm();
  double cog = std::atan2(v.x(), v.y()) / kDeg;  // clockwise from north
  if (cog < 0) cog += 360.0;
  if (cog >= 360.0) cog -= 360.0;
  f.course_over_ground_deg = cog;
  f.hdop = f.fix_valid ? o_.hdop : 99.0;
  f.satellites = f.fix_valid ? o_.satellites : 0;
  return m;
}

void CameraOptions::validate() const {
  timing.validate("camera");
  require(exposure_s > 0 && exposure_s < 0.5 / timing.rate_hz, "camera.exposure_s",
          "must be in (0, half the frame period)");
  try {
    intrinsics.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("camera.intrinsics: ") + e.what());
  }
  mounting.validate("camera.mounting");
}

Eigen::Isometry3d CameraOptions::T_body_cam() const {
  Eigen::Matrix3d base;
  base.col(0) = Eigen::Vector3d::UnitX();   // image right = forward
  base.col(1) = -Eigen::Vector3d::UnitZ();  // image down = down
  base.col(2) = Eigen::Vector3d::UnitY();   // optical axis = port
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = mounting.rotation() * base;
  T.translation() = mounting.position_in_body_m;
  return T;
}

}  // namespace tamar::sim
