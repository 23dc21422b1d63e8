#include "tamar/estimator/orientation_integrator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "tamar/estimator/so3.hpp"

namespace tamar {

void OrientationOptions::validate() const {
  if (!R_cam_imu.allFinite() || std::abs(R_cam_imu.determinant() - 1.0) > 1e-6 ||
      !(R_cam_imu * R_cam_imu.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-6))
    throw std::invalid_argument("OrientationOptions.R_cam_imu: not a rotation (det must be +1; M is applied upstream)");
  if (!(history_s > 0.0)) throw std::invalid_argument("OrientationOptions.history_s must be > 0");
  if (!(max_extrapolation_s >= 0.0)) throw std::invalid_argument("OrientationOptions.max_extrapolation_s must be >= 0");
  if (!(max_gap_s > 0.0)) throw std::invalid_argument("OrientationOptions.max_gap_s must be > 0");
}

OrientationIntegrator::OrientationIntegrator(OrientationOptions options) : options_(options) { options_.validate(); }

void OrientationIntegrator::setInitialOrientation(const Eigen::Matrix3d& R_world_imu) {
  R_initial_ = orthonormalize(R_world_imu);
  if (!history_.empty()) {
    const Eigen::Matrix3d R_new_old = R_initial_ * history_.back().R_world_imu.transpose();
    rotateWorld(R_new_old);
  }
}

void OrientationIntegrator::rotateWorld(const Eigen::Matrix3d& R_newworld_oldworld) {
  for (auto& e : history_) e.R_world_imu = R_newworld_oldworld * e.R_world_imu;
  R_initial_ = R_newworld_oldworld * R_initial_;
}

void OrientationIntegrator::integrate(const ImuSample& s, const Eigen::Vector3d& correction_radps) {
  if (s.frame != ImuFrame::kImuBody)
    throw std::invalid_argument("OrientationIntegrator: sample in the raw SiIMU02 frame; apply M upstream (docs/conventions.md)");
  std::string why;
  if (!s.valid(&why)) throw std::invalid_argument("OrientationIntegrator: invalid IMU sample: " + why);
  if (history_.empty()) {
    history_.push_back({s.t_ns, R_initial_, s.gyro_radps});
    return;
  }
  const Entry& last = history_.back();
  if (s.t_ns <= last.t_ns) {
    ++dropped_;
    return;
  }
  const double dt = nsToSeconds(s.t_ns - last.t_ns);
  Eigen::Vector3d w = 0.5 * (last.gyro_radps + s.gyro_radps) - bias_radps_ + correction_radps;
  if (dt > options_.max_gap_s) {
    // A long gap: the rate over it is unknown. Hold the last orientation (counted, not hidden).
    ++gaps_;
    w.setZero();
  }
  Eigen::Matrix3d R = last.R_world_imu * so3Exp(w * dt);  // eq. 1, per sample
  history_.push_back({s.t_ns, orthonormalize(R), s.gyro_radps});
  const TimeNs keep_from = s.t_ns - secondsToNs(options_.history_s);
  while (history_.size() > 2 && history_[1].t_ns < keep_from) history_.pop_front();
}

std::optional<Eigen::Matrix3d> OrientationIntegrator::orientationAt(TimeNs t) const {
  if (history_.empty()) return std::nullopt;
  const Entry& back = history_.back();
  if (t >= back.t_ns) {
    const double dt = nsToSeconds(t - back.t_ns);
    if (dt > options_.max_extrapolation_s) return std::nullopt;
    return Eigen::Matrix3d(back.R_world_imu * so3Exp((back.gyro_radps - bias_radps_) * dt));
  }
  if (t < history_.front().t_ns) return std::nullopt;
  auto it = std::upper_bound(history_.begin(), history_.end(), t,
                             [](TimeNs v, const Entry& e) { return v < e.t_ns; });
  const Entry& b = *it;
  const Entry& a = *(it - 1);
  const double f = static_cast<double>(t - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  return Eigen::Matrix3d(a.R_world_imu * so3Exp(f * so3Log(a.R_world_imu.transpose() * b.R_world_imu)));
}

std::optional<Eigen::Matrix3d> OrientationIntegrator::cameraOrientationAt(TimeNs t) const {
  auto R = orientationAt(t);
  if (!R) return std::nullopt;
  return Eigen::Matrix3d(*R * options_.R_cam_imu.transpose());
}

}  // namespace tamar
