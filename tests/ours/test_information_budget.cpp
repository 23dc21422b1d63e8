// tamar's information budget: how much of the newest keyframe's position came from the images.
#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include <random>

#include "tamar/ours/information_budget.hpp"

namespace tamar::ours {
namespace {

// A side-looking camera (optical axis +y, image x along +x) moving along x past a bank at 30-120 m.
struct Window {
  std::vector<peers::BaCamera> cams;
  std::vector<Eigen::Vector3d> pts;
  std::vector<peers::BaObservation> obs;
};

Window makeWindow(int n_cams, int n_pts, double prior_sigma_m, bool with_priors) {
  Window w;
  Eigen::Matrix3d R_world_cam;
  R_world_cam.col(0) = Eigen::Vector3d::UnitX();
  R_world_cam.col(1) = -Eigen::Vector3d::UnitZ();
  R_world_cam.col(2) = Eigen::Vector3d::UnitY();
  for (int k = 0; k < n_cams; ++k) {
    peers::BaCamera c;
    c.pose.R_map_cam = R_world_cam;
    c.pose.p_cam_in_map = Eigen::Vector3d(1.5 * k, 0.0, 0.0);
    c.t_s = 0.5 * k;
    c.fixed = k < 2;
    c.fixed_rotation = true;
    if (with_priors) {
      c.p_prior = c.pose.p_cam_in_map;
      c.p_prior_sigma_m = prior_sigma_m;
    }
    w.cams.push_back(c);
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(-20.0, 30.0), uy(30.0, 120.0), uz(-2.0, 8.0);
  for (int j = 0; j < n_pts; ++j) {
    const Eigen::Vector3d X(ux(rng), uy(rng), uz(rng));
    w.pts.push_back(X);
    for (int k = 0; k < n_cams; ++k) {
      const Eigen::Vector3d x = w.cams[static_cast<std::size_t>(k)].pose.R_map_cam.transpose() *
                                (X - w.cams[static_cast<std::size_t>(k)].pose.p_cam_in_map);
      w.obs.push_back({k, j, x / x.z()});
    }
  }
  return w;
}

TEST(InformationBudget, ImagesDominateAWeakPriorAndNotAStrongOne) {
  peers::BundleAdjustmentOptions o;
  o.accel_sigma_mps2 = 0.1;
  const Eigen::Vector3d dir = Eigen::Vector3d::UnitX();
  const Window weak = makeWindow(8, 150, 100.0, true);
  const auto s_weak = newestPositionShare(weak.cams, weak.pts, weak.obs, o, dir);
  ASSERT_TRUE(s_weak);
  EXPECT_GT(s_weak->along_images, 0.9);
  EXPECT_GT(s_weak->cross_images, 0.9);
  const Window strong = makeWindow(8, 150, 1e-4, true);
  const auto s_strong = newestPositionShare(strong.cams, strong.pts, strong.obs, o, dir);
  ASSERT_TRUE(s_strong);
  EXPECT_LT(s_strong->along_images, 0.1);
  EXPECT_LT(s_strong->cross_images, 0.1);
  // Fewer points: less information from the images.
  const Window few = makeWindow(8, 10, 100.0, true);
  const auto s_few = newestPositionShare(few.cams, few.pts, few.obs, o, dir);
  ASSERT_TRUE(s_few);
  EXPECT_GT(s_few->sigma_along_m, s_weak->sigma_along_m);
}

TEST(InformationBudget, NoPriorsMeansAllFromTheImagesAndAHeldCameraHasNone) {
  peers::BundleAdjustmentOptions o;  // no dynamics prior
  const Window w = makeWindow(6, 80, 1.0, false);
  const auto s = newestPositionShare(w.cams, w.pts, w.obs, o, Eigen::Vector3d::UnitX());
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->along_images, 1.0, 1e-6);
  EXPECT_NEAR(s->cross_images, 1.0, 1e-6);
  Window held = w;
  held.cams.back().fixed = true;
  EXPECT_FALSE(newestPositionShare(held.cams, held.pts, held.obs, o, Eigen::Vector3d::UnitX()));
  EXPECT_FALSE(newestPositionShare(w.cams, w.pts, w.obs, o, Eigen::Vector3d::UnitZ()));  // no horizontal direction
}

TEST(AccelerationPrior, ResidualIsTheVelocityChangeOverSigmaTimesDt) {
  const auto cost = peers::makeAccelerationCost(0.0, 1.0, 3.0, 0.5);
  const double pa[3] = {0, 0, 0}, pb[3] = {2, 0, 0}, pc[3] = {8, 1, 0};  // v: (2,0,0) then (3,0.5,0)
  const double* params[3] = {pa, pb, pc};
  double r[3];
  ASSERT_TRUE(cost->Evaluate(params, r, nullptr));
  const double w = 1.0 / (0.5 * 1.5);  // sigma * (t_c - t_a) / 2
  EXPECT_NEAR(r[0], w * 1.0, 1e-12);
  EXPECT_NEAR(r[1], w * 0.5, 1e-12);
  EXPECT_NEAR(r[2], 0.0, 1e-12);
  EXPECT_THROW(peers::makeAccelerationCost(1.0, 1.0, 2.0, 0.5), std::invalid_argument);
  EXPECT_THROW(peers::makeAccelerationCost(0.0, 1.0, 2.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace tamar::ours
