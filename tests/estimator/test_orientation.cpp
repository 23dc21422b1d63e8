// Orientation: exponential map (eq. 1), logarithm, right Jacobians, and the gyro integrator.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "tamar/estimator/orientation_integrator.hpp"
#include "tamar/estimator/so3.hpp"
#include "tamar/test/numeric_jacobian.hpp"

namespace tamar {
namespace {

TEST(So3, ExpMatchesAngleAxisAtIdentitySmallAndNearPi) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> N(0.0, 1.0);
  for (double mag : {0.0, 1e-8, 1e-5, 0.3, 2.0, M_PI - 1e-6}) {
    for (int k = 0; k < 20; ++k) {
      const Eigen::Vector3d axis = Eigen::Vector3d(N(rng), N(rng), N(rng)).normalized();
      const Eigen::Vector3d w = axis * mag;
      const Eigen::Matrix3d ref = Eigen::AngleAxisd(mag, axis).toRotationMatrix();
      EXPECT_LT((so3Exp(w) - ref).norm(), 1e-12) << "|w| = " << mag;
      EXPECT_LT((so3Log(so3Exp(w)) - w).norm(), mag > 3.0 ? 1e-6 : 1e-12) << "|w| = " << mag;
    }
  }
}

TEST(So3, RightJacobianAndItsInverseMatchNumeric) {
  std::mt19937_64 rng(12);
  std::normal_distribution<double> N(0.0, 1.0);
  for (double mag : {1e-8, 0.1, 1.5, 3.0}) {
    const Eigen::Vector3d w = Eigen::Vector3d(N(rng), N(rng), N(rng)).normalized() * mag;
    // Exp(w + d) = Exp(w) Exp(Jr d): numeric d/dd of Log(Exp(w)^T Exp(w + d)).
    auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      return so3Log(so3Exp(w).transpose() * so3Exp(w + Eigen::Vector3d(d)));
    };
    EXPECT_TRUE(test::jacobiansMatch(so3RightJacobian(w), test::numericJacobian(f, 3), 1e-7));
    auto g = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd { return so3Log(so3Exp(w) * so3Exp(Eigen::Vector3d(d))); };
    EXPECT_TRUE(test::jacobiansMatch(so3RightJacobianInverse(w), test::numericJacobian(g, 3), 1e-7));
  }
}

ImuSample sample(TimeNs t, const Eigen::Vector3d& w) {
  ImuSample s;
  s.t_ns = t;
  s.gyro_radps = w;
  s.accel_mps2 = {0, 0, 9.80665};
  return s;
}

TEST(OrientationIntegrator, ConstantRateIsExactAndInterpolates) {
  OrientationIntegrator integ;
  const Eigen::Vector3d w(0.1, -0.2, 0.3);
  for (int i = 0; i <= 200; ++i) integ.integrate(sample(i * 5'000'000, w));  // 200 Hz, 1 s
  const auto R = integ.orientationAt(kNsPerSecond);
  ASSERT_TRUE(R);
  EXPECT_LT((*R - so3Exp(w * 1.0)).norm(), 1e-12);
  const auto Rm = integ.orientationAt(502'500'000);  // between two samples
  ASSERT_TRUE(Rm);
  EXPECT_LT((*Rm - so3Exp(w * 0.5025)).norm(), 1e-12);
  EXPECT_FALSE(integ.orientationAt(kNsPerSecond + 200'000'000));  // beyond the extrapolation limit
  EXPECT_FALSE(integ.orientationAt(-1));
}

TEST(OrientationIntegrator, BiasIsSubtractedAndExtrinsicApplied) {
  OrientationOptions opt;
  opt.R_cam_imu = so3Exp(Eigen::Vector3d(0.3, -1.2, 0.4));
  OrientationIntegrator integ(opt);
  const Eigen::Vector3d bias(0.01, 0.02, -0.03);
  integ.setGyroBias(bias);
  const Eigen::Vector3d w(0.0, 0.0, 0.5);
  for (int i = 0; i <= 100; ++i) integ.integrate(sample(i * 10'000'000, w + bias));
  const auto Rc = integ.cameraOrientationAt(kNsPerSecond);
  ASSERT_TRUE(Rc);
  EXPECT_LT((*Rc - so3Exp(w) * opt.R_cam_imu.transpose()).norm(), 1e-12);
}

TEST(OrientationIntegrator, RefusesRawSiimuFrameAndCountsOutOfOrder) {
  OrientationIntegrator integ;
  ImuSample raw = sample(0, Eigen::Vector3d::Zero());
  raw.frame = ImuFrame::kSiimu02;
  EXPECT_THROW(integ.integrate(raw), std::invalid_argument);
  integ.integrate(sample(10, Eigen::Vector3d::Zero()));
  integ.integrate(sample(5, Eigen::Vector3d::Zero()));
  EXPECT_EQ(integ.droppedSamples(), 1u);
  OrientationOptions bad;
  bad.R_cam_imu = Eigen::Vector3d(1, 1, -1).asDiagonal();  // det -1: M belongs upstream
  EXPECT_THROW(OrientationIntegrator{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace tamar
