// Rotation-group math as free functions. Conventions: docs/conventions.md (right perturbations,
// R = R_hat * Exp(delta)).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tamar {

/// [w]x, the cross-product matrix: skew(a) * b == a.cross(b).
Eigen::Matrix3d skew(const Eigen::Vector3d& w);

/// Exponential map, paper eq. 1: Exp(w) = I + sin|w|/|w| [w]x + (1 - cos|w|)/|w|^2 [w]x^2.
/// Uses the Taylor series near |w| = 0, so Exp is smooth at the identity.
Eigen::Matrix3d so3Exp(const Eigen::Vector3d& w_rad);

/// Inverse of so3Exp on |w| <= pi (the rotation vector of R). Exact near 0 and near pi.
Eigen::Vector3d so3Log(const Eigen::Matrix3d& R);

/// Right Jacobian Jr(w): Exp(w + dw) ~= Exp(w) Exp(Jr(w) dw).
Eigen::Matrix3d so3RightJacobian(const Eigen::Vector3d& w_rad);
/// Its inverse: Log(Exp(w) Exp(d)) ~= w + Jr^-1(w) d.
Eigen::Matrix3d so3RightJacobianInverse(const Eigen::Vector3d& w_rad);

/// Nearest rotation (SVD projection), for matrices that drifted off SO(3) numerically.
Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d& R);

/// Angle of a rotation (rad, in [0, pi]).
double rotationAngle(const Eigen::Matrix3d& R);

}  // namespace tamar
