// Local bundle adjustment of the keyframe peers: the autodiff reprojection residual against
// central differences, and the adjustment itself on a perturbed keyframe window in the scenarios'
// regime (points 25-150 m, 1.5 m between keyframes).
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <limits>
#include <random>

#include "tamar/peers/bundle_adjustment.hpp"
#include "tamar/test/numeric_jacobian.hpp"

namespace tamar::peers {
namespace {

constexpr double kFocal = 660.0;

Eigen::Vector2d residual(ceres::CostFunction& cost, const Eigen::Vector3d& aa, const Eigen::Vector3d& p,
                         const Eigen::Vector3d& X, Eigen::Matrix<double, 2, 9>* J = nullptr) {
  const double* params[3] = {aa.data(), p.data(), X.data()};
  Eigen::Vector2d r;
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J0, J1, J2;
  double* jac[3] = {J0.data(), J1.data(), J2.data()};
  EXPECT_TRUE(cost.Evaluate(params, r.data(), J ? jac : nullptr));
  if (J) *J << J0, J1, J2;
  return r;
}

TEST(PeerBundleAdjustment, ReprojectionJacobiansMatchCentralDifferences) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d aa(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
    const Eigen::Vector3d p(2.0 * u(rng), 0.5 * u(rng), 0.2 * u(rng));
    const Eigen::Matrix3d R = Eigen::AngleAxisd(aa.norm(), aa.normalized()).toRotationMatrix();
    const Eigen::Vector3d X = p + R * Eigen::Vector3d(10.0 * u(rng), 5.0 * u(rng), 25.0 + 60.0 * (u(rng) + 1.0));
    const Eigen::Vector3d m(0.1 * u(rng), 0.1 * u(rng), 1.0);
    const auto cost = makeReprojectionCost(m, kFocal);
    Eigen::Matrix<double, 2, 9> J;
    residual(*cost, aa, p, X, &J);
    const auto numeric = test::numericJacobian(
        [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
          return residual(*cost, aa + d.segment<3>(0), p + d.segment<3>(3), X + d.segment<3>(6));
        },
        9, 1e-6);
    EXPECT_TRUE(test::jacobiansMatch(J, numeric, 1e-5)) << "trial " << trial;
  }
}

// tamar's gyro prior: zero when the rotations are the gyro's with the bias removed, and its
// autodiff Jacobians against central differences.
TEST(PeerBundleAdjustment, GyroCostIsZeroAtTheTruthAndItsJacobiansMatch) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rot = [](const Eigen::Vector3d& v) {
    return v.norm() < 1e-15 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix();
  };
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d aa_a(0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng)), step(0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng));
    const Eigen::Vector3d b(1e-3 * u(rng), 1e-3 * u(rng), 1e-3 * u(rng));
    const double dt = 0.5 + u(rng) * 0.4;
    const Eigen::Matrix3d R_a = rot(aa_a), R_b = R_a * rot(step);
    const Eigen::Matrix3d dR_gyro = rot(step) * rot(b * dt);  // what a gyro reading true + b integrates
    const Eigen::AngleAxisd aa_b_(R_b);
    const Eigen::Vector3d aa_b = aa_b_.angle() * aa_b_.axis();
    const auto cost = makeGyroCost(dR_gyro, dt, 1e-4);
    auto eval = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& bb, const Eigen::Vector3d& bias, Eigen::Matrix<double, 3, 9>* J) {
      const double* params[3] = {a.data(), bb.data(), bias.data()};
      Eigen::Vector3d r;
      Eigen::Matrix<double, 3, 3, Eigen::RowMajor> J0, J1, J2;
      double* jac[3] = {J0.data(), J1.data(), J2.data()};
      EXPECT_TRUE(cost->Evaluate(params, r.data(), J ? jac : nullptr));
      if (J) *J << J0, J1, J2;
      return r;
    };
    EXPECT_LT(eval(aa_a, aa_b, b, nullptr).norm(), 1e-6) << "trial " << trial;          // the truth: zero
    // Without the bias the residual is the bias's angle over the prior's sigma (small angles).
    const double expected = b.norm() * dt / (1e-4 * std::sqrt(dt));
    EXPECT_NEAR(eval(aa_a, aa_b, Eigen::Vector3d::Zero(), nullptr).norm(), expected, 0.01 * expected + 1e-6);
    const Eigen::Vector3d bias_off = b + Eigen::Vector3d(2e-4, -1e-4, 3e-4);
    Eigen::Matrix<double, 3, 9> J;
    eval(aa_a, aa_b, bias_off, &J);
    const auto numeric = test::numericJacobian(
        [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
          return eval(aa_a + d.segment<3>(0), aa_b + d.segment<3>(3), bias_off + d.segment<3>(6), nullptr);
        },
        9, 1e-7);
    EXPECT_TRUE(test::jacobiansMatch(J, numeric, 1e-4)) << "trial " << trial;
  }
  EXPECT_THROW(makeGyroCost(Eigen::Matrix3d::Identity(), 0.0, 1e-4), std::invalid_argument);
  EXPECT_THROW(makeGyroCost(Eigen::Matrix3d::Identity(), 1.0, 0.0), std::invalid_argument);
}

// tamar's crab prior: zero where the direction of travel keeps its angle to the camera's heading
// (whatever the heading, speed or scale), the change of that angle over sigma sqrt(dt) otherwise,
// and its autodiff Jacobians against central differences.
TEST(PeerBundleAdjustment, CrabRateCostMeasuresTheChangeOfCrabAndItsJacobiansMatch) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const double heading_b = M_PI * u(rng), turn = 0.2 * u(rng), crab = 0.3 * u(rng), dcrab = 0.1 * u(rng);
    const double heading_c = heading_b + turn;
    const double t_a = 0.0, t_b = 0.4 + 0.2 * u(rng), t_c = t_b + 0.5 + 0.2 * u(rng), sigma = 0.01;
    const double len_ab = 1.0 + 0.5 * u(rng), len_bc = 2.0 + 0.5 * u(rng);  // any speed, any scale
    auto dir = [](double a) { return Eigen::Vector3d(std::cos(a), std::sin(a), 0.0); };
    const Eigen::Vector3d pa(10.0 * u(rng), 10.0 * u(rng), u(rng));
    const Eigen::Vector3d pb = pa + len_ab * dir(heading_b + crab) + Eigen::Vector3d(0, 0, 0.1 * u(rng));
    auto pcWith = [&](double change) { return Eigen::Vector3d(pb + len_bc * dir(heading_c + crab + change)); };
    const auto cost = makeCrabRateCost(t_a, t_b, t_c, heading_b, heading_c, sigma);
    auto eval = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, Eigen::Matrix<double, 1, 9>* J) {
      const double* params[3] = {a.data(), b.data(), c.data()};
      double r = 0.0;
      Eigen::Matrix<double, 1, 3> J0, J1, J2;
      double* jac[3] = {J0.data(), J1.data(), J2.data()};
      EXPECT_TRUE(cost->Evaluate(params, &r, J ? jac : nullptr));
      if (J) *J << J0, J1, J2;
      return Eigen::Matrix<double, 1, 1>(r);
    };
    EXPECT_LT(std::abs(eval(pa, pb, pcWith(0.0), nullptr)(0)), 1e-9) << "trial " << trial;  // the crab kept: zero
    const double expected = dcrab / (sigma * std::sqrt(0.5 * (t_c - t_a)));
    EXPECT_NEAR(eval(pa, pb, pcWith(dcrab), nullptr)(0), expected, 1e-9 + 1e-9 * std::abs(expected)) << "trial " << trial;
    Eigen::Matrix<double, 1, 9> J;
    const Eigen::Vector3d pc = pcWith(dcrab);
    eval(pa, pb, pc, &J);
    const auto numeric = test::numericJacobian(
        [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
          return eval(pa + d.segment<3>(0), pb + d.segment<3>(3), pc + d.segment<3>(6), nullptr);
        },
        9, 1e-7);
    EXPECT_TRUE(test::jacobiansMatch(J, numeric, 1e-4)) << "trial " << trial;
  }
  EXPECT_THROW(makeCrabRateCost(0.0, 0.0, 1.0, 0.0, 0.0, 0.01), std::invalid_argument);
  EXPECT_THROW(makeCrabRateCost(0.0, 0.5, 1.0, 0.0, 0.0, 0.0), std::invalid_argument);
}

struct Window {
  std::vector<BaCamera> truth_cams;
  std::vector<Eigen::Vector3d> truth_points;
  std::vector<BaObservation> obs;
};

// Six keyframes 1.5 m apart along the camera x axis, points 25-150 m ahead, 0.5 px noise.
Window makeWindow(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.5 / kFocal);
  Window w;
  for (int k = 0; k < 6; ++k) {
    BaCamera c;
    c.pose.R_map_cam = Eigen::AngleAxisd(0.02 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
    c.pose.p_cam_in_map = Eigen::Vector3d(1.5 * k, 0.05 * u(rng), 0.05 * u(rng));
    w.truth_cams.push_back(c);
  }
  for (int j = 0; j < 300; ++j) {
    const double depth = 25.0 + 62.5 * (u(rng) + 1.0);
    w.truth_points.emplace_back(4.0 + 0.5 * depth * u(rng), 0.3 * depth * u(rng), depth);
    for (int k = 0; k < 6; ++k) {
      const auto& c = w.truth_cams[static_cast<std::size_t>(k)].pose;
      const Eigen::Vector3d x = c.R_map_cam.transpose() * (w.truth_points.back() - c.p_cam_in_map);
      w.obs.push_back({k, j, Eigen::Vector3d(x.x() / x.z() + noise(rng), x.y() / x.z() + noise(rng), 1.0)});
    }
  }
  return w;
}

TEST(PeerBundleAdjustment, ReducesReprojectionErrorAndHoldsTheGauge) {
  const Window w = makeWindow(7);
  std::mt19937_64 rng(8);
  std::normal_distribution<double> n(0.0, 1.0);
  auto cams = w.truth_cams;
  auto pts = w.truth_points;
  for (std::size_t k = 2; k < cams.size(); ++k) {
    cams[k].pose.p_cam_in_map += 0.2 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    cams[k].pose.R_map_cam = cams[k].pose.R_map_cam * Eigen::AngleAxisd(0.002, Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized());
  }
  for (auto& p : pts) p *= 1.0 + 0.05 * n(rng);
  cams[0].fixed = cams[1].fixed = true;
  std::vector<BaCamera> truth_cams = w.truth_cams;
  std::vector<Eigen::Vector3d> truth_pts = w.truth_points;
  BundleAdjustmentOptions at_truth;
  at_truth.focal_px = kFocal;
  at_truth.max_iterations = 1;
  for (auto& c : truth_cams) c.fixed = true;
  const double noise_rms = bundleAdjust(truth_cams, truth_pts, w.obs, at_truth).initial_rms_px;
  BundleAdjustmentOptions o;
  o.focal_px = kFocal;
  o.max_iterations = 20;
  const BaReport r = bundleAdjust(cams, pts, w.obs, o);
  EXPECT_GT(r.initial_rms_px, 3.0 * noise_rms);
  EXPECT_LE(r.final_rms_px, noise_rms);  // down to the noise floor (0.5 px each coordinate)
  EXPECT_EQ(cams[0].pose.p_cam_in_map, w.truth_cams[0].pose.p_cam_in_map);
  EXPECT_EQ(cams[1].pose.p_cam_in_map, w.truth_cams[1].pose.p_cam_in_map);
  // Fixing two keyframes fixes the scale: the adjusted poses are the true ones.
  for (std::size_t k = 2; k < cams.size(); ++k)
    EXPECT_LT((cams[k].pose.p_cam_in_map - w.truth_cams[k].pose.p_cam_in_map).norm(), 0.05) << "keyframe " << k;
}

TEST(PeerBundleAdjustment, HeldRotationsStayAndBadIndicesAreRefused) {
  const Window w = makeWindow(9);
  auto cams = w.truth_cams;
  auto pts = w.truth_points;
  for (auto& c : cams) c.fixed_rotation = true;
  cams[0].fixed = cams[1].fixed = true;
  cams[4].pose.p_cam_in_map.x() += 0.2;
  BundleAdjustmentOptions o;
  o.focal_px = kFocal;
  const BaReport r = bundleAdjust(cams, pts, w.obs, o);
  EXPECT_LT(r.final_rms_px, r.initial_rms_px);
  for (std::size_t k = 0; k < cams.size(); ++k)
    EXPECT_TRUE(cams[k].pose.R_map_cam.isApprox(w.truth_cams[k].pose.R_map_cam, 1e-9));
  EXPECT_LT(std::abs(cams[4].pose.p_cam_in_map.x() - w.truth_cams[4].pose.p_cam_in_map.x()), 0.03);
  auto bad = w.obs;
  bad.push_back({99, 0, Eigen::Vector3d::UnitZ()});
  EXPECT_THROW(bundleAdjust(cams, pts, bad, o), std::invalid_argument);
}

// The far point's residual: zero at the truth for a near point (rho = 1/depth) and for a point at
// infinity (rho = 0), and its autodiff Jacobians against central differences.
TEST(PeerBundleAdjustment, HostedPointCostIsZeroAtTheTruthAndItsJacobiansMatch) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rot = [](const Eigen::Vector3d& v) { return Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix(); };
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d aa_h(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)), aa_c(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
    const Eigen::Vector3d p_h(2.0 * u(rng), 0.5 * u(rng), 0.2 * u(rng)), p_c = p_h + Eigen::Vector3d(3.0, 0.2 * u(rng), 0.1 * u(rng));
    const Eigen::Matrix3d R_h = rot(aa_h), R_c = rot(aa_c);
    // A point in front of both: along the host's bearing at 40-2000 m, or at infinity.
    const Eigen::Vector3d dir_c(0.2 * u(rng), 0.1 * u(rng), 1.0);
    const double depth = trial % 4 == 0 ? std::numeric_limits<double>::infinity() : 40.0 + 1000.0 * (u(rng) + 1.0);
    const Eigen::Vector3d ray = R_c * dir_c.normalized();  // the direction both see when far
    const Eigen::Vector3d X = std::isinf(depth) ? Eigen::Vector3d::Zero() : Eigen::Vector3d(p_c + depth * ray);
    const Eigen::Vector3d in_h = std::isinf(depth) ? Eigen::Vector3d(R_h.transpose() * ray) : Eigen::Vector3d(R_h.transpose() * (X - p_h));
    const Eigen::Vector3d in_c = std::isinf(depth) ? Eigen::Vector3d(R_c.transpose() * ray) : Eigen::Vector3d(R_c.transpose() * (X - p_c));
    ASSERT_GT(in_h.z(), 0.0);
    const Eigen::Vector3d m_h = in_h / in_h.z(), m_c = in_c / in_c.z();
    const double rho = std::isinf(depth) ? 0.0 : 1.0 / in_h.norm();
    const auto cost = makeHostedReprojectionCost(m_h, m_c, kFocal);
    auto eval = [&](const Eigen::VectorXd& d, Eigen::Matrix<double, 2, 13>* J) {
      const Eigen::Vector3d a = aa_h + d.segment<3>(0), b = p_h + d.segment<3>(3), c = aa_c + d.segment<3>(6),
                            e = p_c + d.segment<3>(9);
      const double r_ = rho + d(12);
      const double* params[5] = {a.data(), b.data(), c.data(), e.data(), &r_};
      Eigen::Vector2d r;
      Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J0, J1, J2, J3;
      Eigen::Vector2d J4;
      double* jac[5] = {J0.data(), J1.data(), J2.data(), J3.data(), J4.data()};
      EXPECT_TRUE(cost->Evaluate(params, r.data(), J ? jac : nullptr));
      if (J) *J << J0, J1, J2, J3, J4;
      return Eigen::VectorXd(r);
    };
    EXPECT_LT(eval(Eigen::VectorXd::Zero(13), nullptr).norm(), 1e-6) << "trial " << trial << " depth " << depth;
    Eigen::Matrix<double, 2, 13> J;
    eval(Eigen::VectorXd::Zero(13), &J);
    const auto numeric = test::numericJacobian([&](const Eigen::VectorXd& d) { return eval(d, nullptr); }, 13, 1e-7);
    EXPECT_TRUE(test::jacobiansMatch(J, numeric, 1e-4)) << "trial " << trial;
  }
}

// The far points hold the rotations: a window whose near points alone leave a camera's yaw and
// sideways position trading against each other (a sideways motion past a bank), perturbed in yaw.
// Points at 2-5 km, hosted at infinity, bring the yaw back where the bank alone does not.
TEST(PeerBundleAdjustment, FarPointsHoldTheRotationsAndBadOnesAreRefused) {
  const Window w = makeWindow(13);
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.5 / kFocal);
  BaHostedPoints far;
  for (int j = 0; j < 40; ++j) {
    const Eigen::Vector3d X(4000.0 * u(rng), 600.0 * u(rng), 2000.0 + 1500.0 * (u(rng) + 1.0));
    BaHostedPoint hp;
    hp.host = 0;
    const Eigen::Vector3d x0 = w.truth_cams[0].pose.R_map_cam.transpose() * (X - w.truth_cams[0].pose.p_cam_in_map);
    hp.m_host = Eigen::Vector3d(x0.x() / x0.z() + noise(rng), x0.y() / x0.z() + noise(rng), 1.0);
    far.points.push_back(hp);
    for (int k = 1; k < 6; ++k) {
      const auto& c = w.truth_cams[static_cast<std::size_t>(k)].pose;
      const Eigen::Vector3d x = c.R_map_cam.transpose() * (X - c.p_cam_in_map);
      far.observations.push_back({k, j, Eigen::Vector3d(x.x() / x.z() + noise(rng), x.y() / x.z() + noise(rng), 1.0)});
    }
  }
  auto yawError = [&](const std::vector<BaCamera>& cams) {
    double worst = 0.0;
    for (std::size_t k = 0; k < cams.size(); ++k)
      worst = std::max(worst, Eigen::AngleAxisd(cams[k].pose.R_map_cam.transpose() * w.truth_cams[k].pose.R_map_cam).angle());
    return worst;
  };
  auto perturbed = [&] {
    auto cams = w.truth_cams;
    cams[0].fixed = cams[1].fixed = true;
    for (std::size_t k = 2; k < cams.size(); ++k)  // 0.5 deg of yaw per keyframe, about the camera's y axis
      cams[k].pose.R_map_cam = cams[k].pose.R_map_cam * Eigen::AngleAxisd(0.0087 * static_cast<double>(k - 1), Eigen::Vector3d::UnitY());
    return cams;
  };
  // A bank of 30 points (of the window's 300): the near points alone hold the yaw loosely.
  std::vector<BaObservation> bank;
  for (const auto& ob : w.obs)
    if (ob.point < 30) bank.push_back(ob);
  BundleAdjustmentOptions o;
  o.focal_px = kFocal;
  o.max_iterations = 50;
  auto cams = perturbed();
  auto pts = w.truth_points;
  bundleAdjust(cams, pts, bank, o);
  const double without = yawError(cams);
  cams = perturbed();
  pts = w.truth_points;
  auto far_in = far;
  bundleAdjust(cams, pts, bank, o, nullptr, &far_in);
  const double with = yawError(cams);
  std::printf("largest rotation error after the adjustment: %.4f deg with far points, %.4f deg without\n",
              with * 180.0 / M_PI, without * 180.0 / M_PI);
  EXPECT_LT(with, 0.5 * without);
  EXPECT_LT(with * 180.0 / M_PI, 0.05);  // measured 0.030 deg (0.109 without)
  for (const auto& hp : far_in.points) EXPECT_GE(hp.inverse_depth, 0.0);
  // Refused: a host or camera out of range, the host observing itself, a negative inverse depth.
  auto bad = far;
  bad.observations.push_back({0, 0, Eigen::Vector3d::UnitZ()});
  EXPECT_THROW(bundleAdjust(cams, pts, w.obs, o, nullptr, &bad), std::invalid_argument);
  bad = far;
  bad.points[0].host = 17;
  EXPECT_THROW(bundleAdjust(cams, pts, w.obs, o, nullptr, &bad), std::invalid_argument);
  bad = far;
  bad.points[0].inverse_depth = -1e-3;
  EXPECT_THROW(bundleAdjust(cams, pts, w.obs, o, nullptr, &bad), std::invalid_argument);
  bad = far;
  bad.observations[0].point = 40;
  EXPECT_THROW(bundleAdjust(cams, pts, w.obs, o, nullptr, &bad), std::invalid_argument);
}

}  // namespace
}  // namespace tamar::peers
