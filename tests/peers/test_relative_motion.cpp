#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "tamar/peers/relative_motion.hpp"

namespace tamar::peers {
namespace {

struct TwoViews {
  std::vector<Eigen::Vector3d> m_prev, m_cur;
  Eigen::Matrix3d R_prev_cur;
  Eigen::Vector3d p_cur_in_prev;
};

// Points 5-50 m in front of the first camera; the second camera moved sideways (along x, as a
// side-looking camera on a boat does) and turned a little.
TwoViews makeViews(std::uint64_t seed, double noise_px, int n = 150, double min_depth_m = 5.0, double max_depth_m = 50.0,
                   double baseline_m = 1.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> depth(min_depth_m, max_depth_m);
  std::normal_distribution<double> noise(0.0, noise_px / 660.0);
  TwoViews v;
  v.R_prev_cur = Eigen::AngleAxisd(0.02, Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
  v.p_cur_in_prev = baseline_m * Eigen::Vector3d(1.0, 0.05 * u(rng), 0.1 * u(rng));
  while (static_cast<int>(v.m_prev.size()) < n) {
    const Eigen::Vector3d X = Eigen::Vector3d(0.6 * u(rng), 0.45 * u(rng), 1.0) * depth(rng);
    const Eigen::Vector3d Xc = v.R_prev_cur.transpose() * (X - v.p_cur_in_prev);
    if (Xc.z() <= 0.5) continue;
    Eigen::Vector3d a = X / X.z(), b = Xc / Xc.z();
    a.x() += noise(rng); a.y() += noise(rng);
    b.x() += noise(rng); b.y() += noise(rng);
    v.m_prev.push_back(a);
    v.m_cur.push_back(b);
  }
  return v;
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

TEST(PeerEssential, RecoversMotionFromCleanViews) {
  const auto v = makeViews(1, 0.0);
  const auto m = essentialRelativeMotion(v.m_prev, v.m_cur, EssentialOptions{});
  ASSERT_TRUE(m.has_value());
  EXPECT_LT(angleDeg(m->p_cur_in_prev_dir, v.p_cur_in_prev), 0.1);
  EXPECT_LT(Eigen::AngleAxisd(m->R_prev_cur.transpose() * v.R_prev_cur).angle(), 1e-4);
  EXPECT_GE(m->inliers, 140);
}

// The scenarios' keyframe regime: a 1.5 m baseline and a shore 25-150 m away (17-100 baselines).
// OpenCV's default distanceThresh (50 baselines) would throw away the far half of the shore.
TEST(PeerEssential, KeepsTheDistantShoreAtKeyframeBaselines) {
  const auto v = makeViews(5, 0.5, 200, 25.0, 150.0, 1.5);
  const auto m = essentialRelativeMotion(v.m_prev, v.m_cur, EssentialOptions{});
  ASSERT_TRUE(m.has_value());
  EXPECT_GE(m->inliers, 180);
  // One two-view solve at this baseline is only good to a few degrees (rotation and translation
  // trade off in a 62-degree view); keyframe directions come from PnP + bundle adjustment.
  EXPECT_LT(angleDeg(m->p_cur_in_prev_dir, v.p_cur_in_prev), 6.0);
  int far_kept = 0;
  for (std::size_t i = 0; i < v.m_prev.size(); ++i) far_kept += m->inlier[i] ? 1 : 0;
  EXPECT_EQ(far_kept, m->inliers);
}

TEST(PeerTranslationOnly, RecoversDirectionWithKnownRotationUnderNoise) {
  const auto v = makeViews(2, 0.7);
  const auto m = translationOnlyRelativeMotion(v.m_prev, v.m_cur, v.R_prev_cur, TranslationOnlyOptions{});
  ASSERT_TRUE(m.has_value());
  EXPECT_LT(angleDeg(m->p_cur_in_prev_dir, v.p_cur_in_prev), 1.0);
  EXPECT_TRUE(m->R_prev_cur.isApprox(v.R_prev_cur));
}

TEST(PeerTranslationOnly, IsDeterministic) {
  const auto v = makeViews(3, 1.0);
  const auto a = translationOnlyRelativeMotion(v.m_prev, v.m_cur, v.R_prev_cur, TranslationOnlyOptions{});
  const auto b = translationOnlyRelativeMotion(v.m_prev, v.m_cur, v.R_prev_cur, TranslationOnlyOptions{});
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->p_cur_in_prev_dir, b->p_cur_in_prev_dir);
  EXPECT_EQ(a->inliers, b->inliers);
}

TEST(PeerOptions, RejectBadValuesAndTooFewPoints) {
  EssentialOptions e;
  e.confidence = 1.5;
  EXPECT_THROW(e.validate(), std::invalid_argument);
  TranslationOnlyOptions t;
  t.threshold_px = -1;
  EXPECT_THROW(t.validate(), std::invalid_argument);
  const auto v = makeViews(4, 0.0, 4);
  EXPECT_FALSE(essentialRelativeMotion(v.m_prev, v.m_cur, EssentialOptions{}).has_value());
  EXPECT_THROW(essentialRelativeMotion(v.m_prev, {}, EssentialOptions{}), std::invalid_argument);
}

}  // namespace
}  // namespace tamar::peers
