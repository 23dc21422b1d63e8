// Refinement (III-C, eq. 16): analytic Jacobians against numeric ones, and Gauss-Newton on a
// noisy three-view window.
#include <gtest/gtest.h>

#include <random>

#include "tamar/estimator/epipolar.hpp"
#include "tamar/estimator/so3.hpp"
#include "tamar/estimator/window_refiner.hpp"
#include "tamar/synthetic/correspondences.hpp"
#include "tamar/test/numeric_jacobian.hpp"

namespace tamar {
namespace {

TEST(Refiner, EpipolarResidualJacobianMatchesNumeric) {
  std::mt19937_64 rng(21);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Matrix3d Rh = so3Exp(Eigen::Vector3d(N(rng), N(rng), N(rng)));
    const Eigen::Matrix3d Rc = so3Exp(Eigen::Vector3d(N(rng), N(rng), N(rng)));
    const Eigen::Vector3d ph(N(rng), N(rng), N(rng)), pc(N(rng), N(rng), N(rng));
    const Eigen::Vector3d mh(0.3 * N(rng), 0.3 * N(rng), 1.0), mc(0.3 * N(rng), 0.3 * N(rng), 1.0);
    Eigen::Matrix<double, 1, 12> J;
    epipolarResidual(Rh, ph, Rc, pc, mh, mc, &J);
    auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      Eigen::VectorXd r(1);
      r(0) = epipolarResidual(Rh * so3Exp(d.segment<3>(3)), ph + d.segment<3>(0), Rc * so3Exp(d.segment<3>(9)),
                              pc + d.segment<3>(6), mh, mc);
      return r;
    };
    EXPECT_TRUE(test::jacobiansMatch(J, test::numericJacobian(f, 12), 1e-7)) << "case " << k;
  }
}

TEST(Refiner, EpipolarResidualIsZeroOnTrueGeometry) {
  const Eigen::Matrix3d Rh = so3Exp(Eigen::Vector3d(0.1, 0.2, 0.3)), Rc = so3Exp(Eigen::Vector3d(-0.2, 0.1, 0.0));
  const Eigen::Vector3d ph(1, 2, 3), pc(2, 2.5, 3.1), X(5, -1, 20);
  const Eigen::Vector3d xh = Rh.transpose() * (X - ph), xc = Rc.transpose() * (X - pc);
  EXPECT_NEAR(epipolarResidual(Rh, ph, Rc, pc, xh / xh.z(), xc / xc.z()), 0.0, 1e-12);
}

TEST(Refiner, NeedsAFixedViewAndValidIndices) {
  WindowRefiner refiner;
  std::vector<RefinementView> views(2);
  std::vector<RefinementObservation> obs(1);
  obs[0].home = 0;
  obs[0].view = 1;
  EXPECT_THROW(refiner.refine(views, obs), std::invalid_argument);
  views[0].fixed = true;
  obs[0].view = 5;
  EXPECT_THROW(refiner.refine(views, obs), std::invalid_argument);
}

TEST(Refiner, GaussNewtonReducesPositionErrorOnANoisyWindow) {
  double before = 0.0, after = 0.0;
  int improved = 0;
  const int cases = 20;
  for (std::uint64_t seed = 1; seed <= cases; ++seed) {
    synthetic::CorrespondenceOptions o;
    o.views_after_home = 2;
    o.noise_px = 0.5;
    o.lateral_fraction = 1.0;
    o.points_per_view = 150;
    o.max_depth_m = 200.0;
    o.seed = 700 + seed;
    const auto sc = synthetic::makeCorrespondences(o);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> N(0.0, 1.0);
    std::vector<RefinementView> views(3);
    for (int v = 0; v < 3; ++v) {
      auto& rv = views[static_cast<std::size_t>(v)];
      rv.R_world_cam_prior = sc.views[static_cast<std::size_t>(v)].R_world_cam;
      rv.R_world_cam = rv.R_world_cam_prior;
      rv.p_cam_in_world = sc.views[static_cast<std::size_t>(v)].p_cam_in_world;
    }
    views[0].fixed = true;
    views[1].fixed = true;  // positions 0 and 1 known (GPS): view 2 is refined
    views[2].p_cam_in_world += Eigen::Vector3d(N(rng), N(rng), N(rng)) * 0.15;
    std::vector<RefinementObservation> obs;
    for (int k = 1; k <= 2; ++k)
      for (const auto& c : sc.observations[static_cast<std::size_t>(k - 1)]) obs.push_back({c.home, k, c.m_home, c.m_cur});
    const double e0 = (views[2].p_cam_in_world - sc.views[2].p_cam_in_world).norm();
    const auto res = WindowRefiner().refine(views, obs);
    ASSERT_TRUE(res.ok);
    EXPECT_LE(res.final_cost, res.initial_cost);
    const double e1 = (views[2].p_cam_in_world - sc.views[2].p_cam_in_world).norm();
    before += e0 / cases;
    after += e1 / cases;
    improved += e1 < e0 ? 1 : 0;
  }
  std::printf("refinement: mean position error %.4f m before, %.4f m after\n", before, after);
  EXPECT_LT(after, 0.3 * before);
  EXPECT_GE(improved, 18);
}

}  // namespace
}  // namespace tamar
