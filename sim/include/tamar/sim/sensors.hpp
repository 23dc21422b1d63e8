// Sensor models: the SiIMU02 IMU (Kalibr noise model), the GPS receiver and the Flea3 camera
// trigger. Each turns truth (BoatState) into what the real sensor would report.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <random>
#include <string>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/estimator/messages.hpp"
#include "tamar/sim/boat.hpp"
#include "tamar/sim/camera_sensor.hpp"
#include "tamar/sim/clock.hpp"
#include "tamar/wire/geodesy.hpp"
#include "tamar/wire/siimu02.hpp"

namespace tamar::sim {

/// A mounting on the boat: position in the body frame and roll/pitch/yaw (deg) of the sensor's
/// frame relative to a base orientation the sensor defines.
struct Mounting {
  Eigen::Vector3d position_in_body_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_deg = Eigen::Vector3d::Zero();
  void validate(const std::string& prefix) const;
  Eigen::Matrix3d rotation() const;  ///< Rz(yaw) Ry(pitch) Rx(roll)
};

/// IMU model (Kalibr convention, continuous-time densities; ../shared/notes/sim-models.md):
///   measured = (I + scale + misalignment) true + b + n,  n[k] = sigma / sqrt(dt) w[k],
///   b[k] = b[k-1] + sigma_b sqrt(dt) w'[k],  b[0] = turn-on bias.
/// Defaults: the tactical-grade SiIMU02 the paper used (`imu.grade: siimu02`), from secondary
/// sources, not the datasheet, with their uncertainty in docs/scenarios.md; `imuGrade("mems")`
/// gives the former default, EuRoC's ADIS16448.
struct ImuOptions {
  SensorTiming timing{250.0, 0.0, 0.0};
  double gyroscope_noise_density = 8.7e-5;         ///< rad/s/sqrt(Hz): ARW 0.3 deg/sqrt(h) (0.1-0.5)
  double gyroscope_random_walk = 2.0e-6;           ///< rad/s^2/sqrt(Hz): ~4 deg/h in-run over ~100 s (1.5-6.5)
  double accelerometer_noise_density = 1.0e-3;     ///< m/s^2/sqrt(Hz): VRW ~0.06 m/s/sqrt(h)
  double accelerometer_random_walk = 1.0e-4;       ///< m/s^3/sqrt(Hz)
  double gyroscope_turn_on_bias_radps = 3.6e-4;    ///< per axis: 75 deg/h turn-on repeatability (50-100)
  double accelerometer_turn_on_bias_mps2 = 7.4e-3; ///< per axis: 0.75 mg (0.5-1)
  double scale_factor_ppm = 500.0;                 ///< standard deviation per axis
  double misalignment_rad = 2e-4;                  ///< standard deviation per off-diagonal term
  Mounting mounting{Eigen::Vector3d(0.3, 0.0, 0.2), Eigen::Vector3d::Zero()};  ///< T_body_imu
  bool legacy_log = false;               ///< also emit the paper's sample-and-hold log
  double legacy_log_rate_hz = 1.0 / 0.0075;  ///< the recorder's timer (nominally "150 Hz")
  double temperature_c = 25.0;
  double resonator_hz = 14000.0;         ///< assumption: no public figure
  void validate() const;
};

/// The noise figures of an IMU grade: "siimu02" (the default ImuOptions) or "mems" (EuRoC's
/// ADIS16448: 5e-4 rad/s, about 100 deg/h, turn-on bias). Timing, mounting and the SiIMU02
/// housekeeping are left at their defaults. Throws std::invalid_argument for another name.
ImuOptions imuGrade(const std::string& grade);

/// The IMU: truth at its mounting, noise, the SiIMU02 message, and the decoded sample.
class ImuModel {
 public:
  ImuModel(const ImuOptions& options, std::uint64_t seed);
  /// One sample at the truth's instant; `count` is the message counter.
  wire::Siimu02Message measure(const BoatState& truth, std::uint16_t count);
  /// Truth at the mounting in the IMU frame: angular rate (rad/s) and specific force (m/s^2).
  void truthAtMounting(const BoatState& truth, Eigen::Vector3d& gyro_radps, Eigen::Vector3d& accel_mps2) const;
  const Eigen::Isometry3d& T_body_imu() const { return T_body_imu_; }
  const Eigen::Vector3d& gyroBias() const { return b_gyro_; }
  const Eigen::Vector3d& accelBias() const { return b_accel_; }

 private:
  ImuOptions o_;
  Eigen::Isometry3d T_body_imu_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
  Eigen::Vector3d b_gyro_, b_accel_;
  Eigen::Matrix3d K_gyro_, K_accel_;  // I + scale + misalignment
  TimeNs last_t_ns_ = -1;
  Eigen::Vector3d noise();
};

/// GPS receiver model.
struct GpsOptions {
  SensorTiming timing{1.0, 0.0, 0.0};
  double horizontal_noise_m = 1.5;        ///< RMS horizontal white noise (per axis: / sqrt 2)
  double vertical_noise_m = 2.5;          ///< standard deviation
  double bias_random_walk_m = 0.15;       ///< m/sqrt(s), per horizontal axis
  double bias_time_constant_s = 60.0;     ///< PX4-style: bias += rw dt - bias / tau dt
  double latency_s = 0.12;                ///< epoch to sentence arrival
  double speed_noise_mps = 0.05;          ///< per horizontal velocity axis
  double hdop = 0.9;
  int satellites = 9;
  Mounting antenna{Eigen::Vector3d(0.0, 0.0, 0.8), Eigen::Vector3d::Zero()};
  double dropout_rate_per_hour = 0.0;     ///< random dropouts (Poisson starts)
  double dropout_mean_length_s = 5.0;     ///< exponential lengths
  std::string talker = "GP";
  double geoid_separation_m = 52.0;       ///< EGM96 near the Tamar valley, for GGA's MSL height
  void validate() const;
};

/// The scheduled GPS-denied window of the scenario.
struct OutageOptions {
  bool enabled = true;
  double start_s = 20.0;
  double end_s = 1e9;  ///< "to the end" by default
  void validate() const;
};

struct GpsMeasurement {
  GpsFix fix;                           ///< t_ns = measurement epoch
  Eigen::Vector3d p_measured_in_world_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_antenna_in_world_m = Eigen::Vector3d::Zero();  ///< truth
  bool in_scheduled_outage = false;
  bool in_random_dropout = false;
};

class GpsModel {
 public:
  GpsModel(const GpsOptions& gps, const OutageOptions& outage, const wire::LocalTangentPlane& plane, std::uint64_t seed);
  GpsMeasurement measure(const BoatState& truth);

 private:
  GpsOptions o_;
  OutageOptions outage_;
  wire::LocalTangentPlane plane_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
  Eigen::Vector2d bias_ = Eigen::Vector2d::Zero();
  double dropout_left_s_ = 0.0;
  TimeNs last_t_ns_ = -1;
};

/// Camera model: the Flea3 intrinsics, the extrinsic on the left hull, the trigger timing.
struct CameraOptions {
  SensorTiming timing{20.0, 0.0, 0.0};
  double exposure_s = 0.005;  ///< frames are stamped at mid-exposure
  PinholeRadtan intrinsics = flea3Default();
  /// T_body_cam: position, and rpy (deg) relative to "looking to port, level" (cam z = body +y,
  /// cam x = body +x, cam y = body -z).
  Mounting mounting{Eigen::Vector3d(0.0, 0.8, 0.6), Eigen::Vector3d::Zero()};
  CameraSensorOptions sensor;  ///< noise, gain, blur, vignetting of the rendered frames
  void validate() const;
  Eigen::Isometry3d T_body_cam() const;
};

}  // namespace tamar::sim
