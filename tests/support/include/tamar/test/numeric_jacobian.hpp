// Numeric Jacobians by central differences, and a gtest assertion comparing them with analytic
// ones. Header-only. A model f: R^n -> R^m is given as a callable taking the perturbation vector
// (the caller applies it however its manifold wants, e.g. R * Exp(d) for rotations).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <functional>

namespace tamar::test {

/// d f / d delta at delta = 0, central differences with step `h`.
inline Eigen::MatrixXd numericJacobian(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f, int n,
                                       double h = 1e-6) {
  const Eigen::VectorXd f0 = f(Eigen::VectorXd::Zero(n));
  Eigen::MatrixXd J(f0.size(), n);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
    d(i) = h;
    const Eigen::VectorXd fp = f(d);
    d(i) = -h;
    const Eigen::VectorXd fm = f(d);
    J.col(i) = (fp - fm) / (2.0 * h);
  }
  return J;
}

/// Asserts |J_analytic - J_numeric| <= tol * max(1, |J_numeric|) element-wise, naming the worst entry.
inline ::testing::AssertionResult jacobiansMatch(const Eigen::MatrixXd& J_analytic, const Eigen::MatrixXd& J_numeric,
                                                 double tol = 1e-6) {
  if (J_analytic.rows() != J_numeric.rows() || J_analytic.cols() != J_numeric.cols())
    return ::testing::AssertionFailure() << "shape " << J_analytic.rows() << "x" << J_analytic.cols() << " vs "
                                         << J_numeric.rows() << "x" << J_numeric.cols();
  if (!J_analytic.allFinite()) return ::testing::AssertionFailure() << "analytic Jacobian is not finite";
  const double scale = std::max(1.0, J_numeric.cwiseAbs().maxCoeff());
  Eigen::Index r = 0, c = 0;
  const double worst = (J_analytic - J_numeric).cwiseAbs().maxCoeff(&r, &c);
  if (worst <= tol * scale) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "entry (" << r << "," << c << "): analytic " << J_analytic(r, c)
                                       << " vs numeric " << J_numeric(r, c) << " (|diff| " << worst
                                       << " > " << tol * scale << ")\nanalytic:\n"
                                       << J_analytic << "\nnumeric:\n"
                                       << J_numeric;
}

}  // namespace tamar::test
