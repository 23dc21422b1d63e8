#include "tamar/estimator/so3.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace tamar {

Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return S;
}

Eigen::Matrix3d so3Exp(const Eigen::Vector3d& w) {
  // Paper eq. 1 (Rodrigues). Coefficients a = sin(t)/t, b = (1 - cos t)/t^2 by series below 1e-4.
  const double t2 = w.squaredNorm();
  const double t = std::sqrt(t2);
  double a, b;
  if (t < 1e-4) {
    a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0;
    b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
  } else {
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / t2;
  }
  const Eigen::Matrix3d W = skew(w);
  return Eigen::Matrix3d::Identity() + a * W + b * W * W;
}

Eigen::Vector3d so3Log(const Eigen::Matrix3d& R) {
  const double c = 0.5 * (R.trace() - 1.0);
  const Eigen::Vector3d v(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));  // 2 sin(t) axis
  const double t = std::atan2(0.5 * v.norm(), c);  // accurate at 0 and at pi, unlike acos
  if (t < 1e-4) {
    // sin(t)/t ~ 1 - t^2/6; v = 2 sin t * axis.
    return 0.5 * v * (1.0 + t * t / 6.0);
  }
  if (t > M_PI - 1e-3) {
    // Near pi the antisymmetric part vanishes: take the axis from the symmetric part R + I = 2 a a^T.
    // Symmetric part only: (R + R^T)/2 = cos t I + (1 - cos t) a a^T.
    const Eigen::Matrix3d B = 0.5 * (0.5 * (R + R.transpose()) + Eigen::Matrix3d::Identity());
    int k = 0;
    B.diagonal().maxCoeff(&k);
    Eigen::Vector3d axis = B.col(k) / std::sqrt(std::max(B(k, k), 1e-300));
    if (axis.dot(v) < 0.0) axis = -axis;  // keep the sign the small antisymmetric part says
    return t * axis.normalized();
  }
  return 0.5 * t / std::sin(t) * v;
}

Eigen::Matrix3d so3RightJacobian(const Eigen::Vector3d& w) {
  const double t2 = w.squaredNorm();
  const double t = std::sqrt(t2);
  const Eigen::Matrix3d W = skew(w);
  if (t < 1e-4) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 6.0;
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(t)) / t2 * W + (t - std::sin(t)) / (t2 * t) * W * W;
}

Eigen::Matrix3d so3RightJacobianInverse(const Eigen::Vector3d& w) {
  const double t2 = w.squaredNorm();
  const double t = std::sqrt(t2);
  const Eigen::Matrix3d W = skew(w);
  if (t < 1e-4) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 12.0;
  const double c = 1.0 / t2 - (1.0 + std::cos(t)) / (2.0 * t * std::sin(t));
  return Eigen::Matrix3d::Identity() + 0.5 * W + c * W * W;
}

Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d& R) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  const Eigen::Matrix3d V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0.0) U.col(2) = -U.col(2);
  return U * V.transpose();
}

double rotationAngle(const Eigen::Matrix3d& R) { return so3Log(R).norm(); }

}  // namespace tamar
