// Translation with known rotation (eqs. 5, 10, 11) on the seeded extreme-depth set.
#include <gtest/gtest.h>

#include "tamar/estimator/so3.hpp"
#include "tamar/estimator/translation_solver.hpp"
#include "tamar/synthetic/correspondences.hpp"

namespace tamar {
namespace {

using synthetic::CorrespondenceOptions;
using synthetic::makeCorrespondences;

Eigen::Vector3d trueBaselineHome(const synthetic::CorrespondenceScene& sc, int home, int cur) {
  return sc.views[static_cast<std::size_t>(home)].R_world_cam.transpose() *
         (sc.views[static_cast<std::size_t>(cur)].p_cam_in_world - sc.views[static_cast<std::size_t>(home)].p_cam_in_world);
}

TEST(Translation, DeterminantRowIsEquation10) {
  const Eigen::Vector3d m1(0.1, -0.2, 1.0), m2(0.15, -0.18, 1.0);
  const Eigen::Vector3d a = determinantRow(m1, m2);
  const double dx = m2.x() - m1.x(), dy = m2.y() - m1.y();
  // eq. 10: -(dy) bx + (dx) by + (dy x' - dx y') bz = 0; ours is -1 times that row.
  EXPECT_NEAR(a.x(), dy, 1e-15);
  EXPECT_NEAR(a.y(), -dx, 1e-15);
  EXPECT_NEAR(a.z(), -(dy * m2.x() - dx * m2.y()), 1e-15);
  EXPECT_FALSE(unrotate(so3Exp(Eigen::Vector3d(0, M_PI, 0)), Eigen::Vector3d(0, 0, 1)));  // behind
}

TEST(Translation, NoiseFreeFirstPairDirectionIsExact) {
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    CorrespondenceOptions o;
    o.noise_px = 0.0;
    o.seed = seed;
    const auto sc = makeCorrespondences(o);
    const Eigen::Matrix3d R_hc = sc.views[0].R_world_cam.transpose() * sc.views[1].R_world_cam;
    const auto sol = solveBaselineDirection(R_hc, sc.observations[0]);
    ASSERT_FALSE(sol.degenerate);
    const Eigen::Vector3d b = trueBaselineHome(sc, 0, 1).normalized();
    EXPECT_LT((sol.b_home_unit - b).norm(), 1e-9) << "seed " << seed;
  }
}

TEST(Translation, NoiseFreeMultiViewPositionIsExactAndScaleAware) {
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    CorrespondenceOptions o;
    o.noise_px = 0.0;
    o.views_after_home = 3;
    o.lateral_fraction = 0.3;
    o.seed = seed;
    const auto sc = makeCorrespondences(o);
    for (int k = 2; k <= 3; ++k) {  // views with several home views: non-homogeneous
      const auto rows = buildTranslationRows(std::span(sc.views.data(), static_cast<std::size_t>(k)),
                                             sc.views[static_cast<std::size_t>(k)].R_world_cam,
                                             sc.observations[static_cast<std::size_t>(k - 1)]);
      const auto sol = solvePosition(rows);
      ASSERT_TRUE(sol.ok) << "seed " << seed;
      const Eigen::Vector3d truth = sc.views[static_cast<std::size_t>(k)].p_cam_in_world;
      const double baseline = (truth - sc.views[static_cast<std::size_t>(k - 1)].p_cam_in_world).norm();
      EXPECT_LT((sol.p_cur_in_world - truth).norm() / baseline, 1e-9) << "seed " << seed << " view " << k;
    }
  }
}

TEST(Translation, NoisyMultiViewRecoversAbsolutePositionWithoutAPrior) {
  // Scale from the known earlier positions alone (0.5 px noise, non-collinear motion).
  double worst = 0.0;
  std::vector<double> errs;
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    CorrespondenceOptions o;
    o.noise_px = 0.5;
    o.views_after_home = 2;
    o.lateral_fraction = 1.0;  // a clear turn: collinear motion leaves the scale unobservable
    o.points_per_view = 200;
    o.min_depth_m = 3.0;
    o.max_depth_m = 100.0;
    o.seed = 100 + seed;
    const auto sc = makeCorrespondences(o);
    const auto rows = buildTranslationRows(std::span(sc.views.data(), 2), sc.views[2].R_world_cam, sc.observations[1]);
    const auto sol = solvePosition(rows);
    ASSERT_TRUE(sol.ok);
    // Scale is observable only when the motion turns: skip near-collinear draws (< 20 deg).
    const Eigen::Vector3d s1 = sc.views[1].p_cam_in_world - sc.views[0].p_cam_in_world;
    const Eigen::Vector3d s2 = sc.views[2].p_cam_in_world - sc.views[1].p_cam_in_world;
    if (s1.normalized().cross(s2.normalized()).norm() < std::sin(20.0 * M_PI / 180.0)) continue;
    const double e = (sol.p_cur_in_world - sc.views[2].p_cam_in_world).norm() / o.step_m;
    errs.push_back(e);
    worst = std::max(worst, e);
  }
  ASSERT_GE(errs.size(), 10u);
  std::sort(errs.begin(), errs.end());
  std::printf("noisy multi-view: position error median %.3f, worst %.3f of the step\n", errs[errs.size() / 2], worst);
  EXPECT_LT(errs[errs.size() / 2], 0.05);
  EXPECT_LT(worst, 0.25);
}

TEST(Translation, SignRightOn1000RandomCasesIncludingLowParallax) {
  // The sign is only meaningful where the axis itself is determined: we count a sign error on
  // every case whose estimated axis is within 60 deg of the truth (|cos| > 0.5), and require
  // that all ordinary cases and most low-parallax ones qualify.
  int wrong = 0, qualified = 0, qualified_normal = 0, low_cases = 0, low_parallax = 0;
  for (int i = 0; i < 1000; ++i) {
    CorrespondenceOptions o;
    o.seed = 5000 + static_cast<std::uint64_t>(i);
    o.noise_px = 1.0;
    o.points_per_view = 60;
    // A third of the cases: 30 cm steps with points beyond 10 m: median parallax well below
    // 0.3 deg, at most ~20 px of disparity on the nearest point. (Shorter steps at 1 px noise
    // leave the axis itself undetermined: the x/z bas-relief ambiguity of a narrow field of view.)
    const bool low = i % 3 == 0;
    o.step_m = low ? 0.3 : 0.2 + 0.8 * (i % 7) / 6.0;
    o.min_depth_m = low ? 10.0 : 3.0;
    const auto sc = makeCorrespondences(o);
    const Eigen::Matrix3d R_hc = sc.views[0].R_world_cam.transpose() * sc.views[1].R_world_cam;
    const auto sol = solveBaselineDirection(R_hc, sc.observations[0], {}, 0.0);
    ASSERT_FALSE(sol.degenerate);
    const double c = sol.b_home_unit.dot(trueBaselineHome(sc, 0, 1).normalized());
    low_cases += low ? 1 : 0;
    if (low) low_parallax += sol.median_parallax_rad < 5e-3 ? 1 : 0;
    if (std::abs(c) <= 0.5) continue;
    ++qualified;
    qualified_normal += low ? 0 : 1;
    if (c < 0.0) ++wrong;
  }
  std::printf("sign: %d of 1000 cases with a determined axis, %d wrong; %d of %d low cases below 0.3 deg median parallax\n",
              qualified, wrong, low_parallax, low_cases);
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(qualified_normal, 1000 - low_cases);  // every ordinary case has a determined axis
  EXPECT_GE(qualified, 850);                      // and most low-parallax ones too (measured: 885)
  EXPECT_GT(low_parallax, 300);  // the low-parallax cases really are
}

TEST(Translation, PureRotationGivesZeroTranslationAndNoCrash) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    CorrespondenceOptions o;
    o.pure_rotation = true;
    o.noise_px = seed % 2 ? 0.0 : 0.5;
    o.seed = seed;
    const auto sc = makeCorrespondences(o);
    const Eigen::Matrix3d R_hc = sc.views[0].R_world_cam.transpose() * sc.views[1].R_world_cam;
    // 0.5 px of noise alone gives ~1.1e-3 rad of median "parallax"; the threshold sits above it.
    const auto sol = solveBaselineDirection(R_hc, sc.observations[0], {}, 2.5e-3);
    EXPECT_TRUE(sol.degenerate);
    EXPECT_EQ(sol.b_home_unit.norm(), 0.0);
    EXPECT_LT(sol.median_parallax_rad, 2.5e-3);
  }
}

TEST(Translation, SingularSystemIsReportedNotInvented) {
  TranslationRows rows;
  rows.n_world = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX() * 2.0};
  rows.rhs = {1.0, 2.0};
  rows.usable = {1, 1};
  const auto sol = solvePosition(rows);
  EXPECT_FALSE(sol.ok);
  EXPECT_FALSE(std::isfinite(sol.condition_number) && sol.condition_number < 1e12);
  const PositionPrior prior = PositionPrior::isotropic(Eigen::Vector3d(0.0, 5.0, 6.0), 1.0);
  const auto with_prior = solvePosition(rows, {}, prior);
  ASSERT_TRUE(with_prior.ok);
  EXPECT_NEAR(with_prior.p_cur_in_world.x(), 1.0, 0.2);  // data fix x; the prior fixes y, z
  EXPECT_NEAR(with_prior.p_cur_in_world.y(), 5.0, 1e-12);
  EXPECT_NEAR(with_prior.p_cur_in_world.z(), 6.0, 1e-12);
}

}  // namespace
}  // namespace tamar
