// Orientation from gyro samples by the exponential map per sample (paper eq. 1).
//
// Input samples are in the right-handed `imu` frame: the SiIMU02's left-handed axis map M
// (det M = -1) is applied upstream, where the packets are decoded (ImuSample::frame == kImuBody).
// Samples in the raw kSiimu02 frame are refused. The integrator keeps R_world_imu(t) at every
// sample and answers R_world_cam(t) at any frame time by geodesic interpolation between the two
// samples around it: R_world_cam = R_world_imu * R_cam_imu^T.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <deque>
#include <optional>

#include "tamar/estimator/messages.hpp"

namespace tamar {

struct OrientationOptions {
  Eigen::Matrix3d R_cam_imu = Eigen::Matrix3d::Identity();  ///< camera-IMU extrinsic rotation
  double history_s = 10.0;          ///< how far back orientations are kept (s)
  double max_extrapolation_s = 0.05;  ///< a frame later than the last sample by more than this: no answer
  double max_gap_s = 0.5;           ///< gap between samples beyond which integration restarts the clock (counted)

  void validate() const;  ///< throws std::invalid_argument naming the field
  bool operator==(const OrientationOptions&) const = default;
};

class OrientationIntegrator {
 public:
  explicit OrientationIntegrator(OrientationOptions options = {});

  /// Sets the attitude at the first (or next) sample; default is the identity.
  void setInitialOrientation(const Eigen::Matrix3d& R_world_imu);
  /// Gyro bias (rad/s, imu frame) subtracted from every later sample.
  void setGyroBias(const Eigen::Vector3d& bias_radps) { bias_radps_ = bias_radps; }
  const Eigen::Vector3d& gyroBias() const { return bias_radps_; }
  /// Rotates the whole stored history on the left (world re-alignment, e.g. yaw from GPS).
  void rotateWorld(const Eigen::Matrix3d& R_newworld_oldworld);

  /// Integrates one sample: R(t_k) = R(t_{k-1}) * Exp((0.5 (w_{k-1} + w_k) - bias + c) dt) (eq. 1
  /// with the midpoint rate). `correction_radps` c (imu frame) is added to the rate over this step:
  /// the front end's tilt correction from gravity (zero: eq. 1 alone). Throws
  /// std::invalid_argument on a raw-SiIMU02 or invalid sample; out-of-order samples are dropped and
  /// counted.
  void integrate(const ImuSample& sample, const Eigen::Vector3d& correction_radps = Eigen::Vector3d::Zero());

  /// R_world_imu at time t, interpolated; nullopt before the first sample, or too far beyond the last.
  std::optional<Eigen::Matrix3d> orientationAt(TimeNs t_ns) const;
  /// R_world_cam at time t (R_world_imu * R_cam_imu^T).
  std::optional<Eigen::Matrix3d> cameraOrientationAt(TimeNs t_ns) const;
  /// R_world_imu at the last sample; identity before any.
  Eigen::Matrix3d lastOrientation() const { return history_.empty() ? R_initial_ : history_.back().R_world_imu; }

  bool empty() const { return history_.empty(); }
  TimeNs lastTime() const { return history_.empty() ? 0 : history_.back().t_ns; }
  std::size_t droppedSamples() const { return dropped_; }
  std::size_t gapsBridged() const { return gaps_; }

 private:
  struct Entry {
    TimeNs t_ns;
    Eigen::Matrix3d R_world_imu;
    Eigen::Vector3d gyro_radps;  ///< raw rate at this sample (bias not removed)
  };
  OrientationOptions options_;
  Eigen::Matrix3d R_initial_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d bias_radps_ = Eigen::Vector3d::Zero();
  std::deque<Entry> history_;
  std::size_t dropped_ = 0;
  std::size_t gaps_ = 0;
};

}  // namespace tamar
