// MLESAC (III-B) on the seeded extreme-depth set; side by side with OpenGV's known-rotation
// translation RANSAC on identical data.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/relative_pose/methods.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/relative_pose/TranslationOnlySacProblem.hpp>

#include "tamar/estimator/epipolar.hpp"
#include "tamar/estimator/mlesac.hpp"
#include "tamar/synthetic/correspondences.hpp"

namespace tamar {
namespace {

using synthetic::CorrespondenceOptions;
using synthetic::makeCorrespondences;

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

TEST(Mlesac, OptionsValidateNamesTheField) {
  MlesacOptions o;
  o.cutoff_deg = 10.0;
  try {
    o.validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cutoff_deg"), std::string::npos);
  }
}

TEST(Mlesac, EpipolarCosinePenalisesNegativeDepthInOneView) {
  // Forward motion b = z: a point in front of both cameras moves away from the epipole, cos = 1;
  // the same ray reflected through the epipole (negative depth in exactly one view) gives cos = -1.
  const Eigen::Vector3d b(0, 0, 1);
  const Eigen::Vector3d X(1.0, 0.5, 5.0);
  const Eigen::Vector3d m1 = X / X.z();
  const Eigen::Vector3d Xc = X - b;
  const Eigen::Vector3d m2 = Xc / Xc.z();
  EXPECT_NEAR(epipolarPlaneCosine(m1, Eigen::Matrix3d::Identity(), m2, b), 1.0, 1e-12);
  const Eigen::Vector3d m2_reflected(-m2.x(), -m2.y(), 1.0);
  EXPECT_NEAR(epipolarPlaneCosine(m1, Eigen::Matrix3d::Identity(), m2_reflected, b), -1.0, 1e-12);
  // b = 0 (pure rotation): the plain cosine between m1 and R m2.
  EXPECT_NEAR(epipolarPlaneCosine(m1, Eigen::Matrix3d::Identity(), m1, Eigen::Vector3d::Zero()), 1.0, 1e-12);
}

// Kimera-style: 80 inliers + 20 outliers, 1 px noise: every inlier kept, every outlier rejected.
TEST(Mlesac, FirstPairKeepsEveryInlierAndRejectsEveryOutlier) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    CorrespondenceOptions o;
    o.points_per_view = 100;
    o.outlier_fraction = 0.2;
    o.noise_px = 1.0;
    o.seed = seed;
    const auto sc = makeCorrespondences(o);
    const Eigen::Matrix3d R_hc = sc.views[0].R_world_cam.transpose() * sc.views[1].R_world_cam;
    MlesacOptions mo;
    mo.seed = seed;
    TranslationMlesac mlesac(mo);
    const auto res = mlesac.estimateDirection(R_hc, sc.observations[0]);
    ASSERT_TRUE(res.ok) << "seed " << seed;
    int kept_in = 0, kept_out = 0;
    for (std::size_t i = 0; i < res.inlier.size(); ++i) {
      if (sc.is_outlier[0][i]) kept_out += res.inlier[i];
      else kept_in += res.inlier[i];
    }
    EXPECT_EQ(kept_in, 80) << "seed " << seed;
    EXPECT_EQ(kept_out, 0) << "seed " << seed;
    const Eigen::Vector3d b = sc.views[0].R_world_cam.transpose() * (sc.views[1].p_cam_in_world - sc.views[0].p_cam_in_world);
    EXPECT_LT(angleDeg(res.b_home_unit, b), 5.0) << "seed " << seed;
  }
}

TEST(Mlesac, MultiViewKeepsEveryInlierRejectsEveryOutlierAndIsScaleAware) {
  // Two home views with known positions, no prior: the scale comes from the geometry, which needs
  // the motion to turn. Near-collinear draws (< 30 deg) are skipped; the position must then match
  // the oracle least-squares fit on the true inliers.
  int cases = 0;
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    CorrespondenceOptions o;
    o.points_per_view = 100;
    o.outlier_fraction = 0.2;
    o.noise_px = 1.0;
    o.views_after_home = 2;
    o.lateral_fraction = 1.0;
    o.min_depth_m = 3.0;
    o.max_depth_m = 5000.0;
    o.seed = 200 + seed;
    const auto sc = makeCorrespondences(o);
    const Eigen::Vector3d s1 = sc.views[1].p_cam_in_world - sc.views[0].p_cam_in_world;
    const Eigen::Vector3d s2 = sc.views[2].p_cam_in_world - sc.views[1].p_cam_in_world;
    if (s1.normalized().cross(s2.normalized()).norm() < 0.5) continue;
    ++cases;
    const std::span<const KnownView> views(sc.views.data(), 2);
    const auto rows = buildTranslationRows(views, sc.views[2].R_world_cam, sc.observations[1]);
    MlesacOptions mo;
    mo.seed = seed;
    TranslationMlesac mlesac(mo);
    const auto res = mlesac.estimate(views, sc.views[2].R_world_cam, sc.observations[1], rows);
    ASSERT_TRUE(res.ok) << "seed " << seed;
    int kept_in = 0, kept_out = 0;
    std::vector<int> true_inliers;
    for (std::size_t i = 0; i < res.inlier.size(); ++i) {
      if (sc.is_outlier[1][i]) kept_out += res.inlier[i];
      else {
        kept_in += res.inlier[i];
        true_inliers.push_back(static_cast<int>(i));
      }
    }
    EXPECT_EQ(kept_in, 80) << "seed " << seed;
    EXPECT_EQ(kept_out, 0) << "seed " << seed;
    const Eigen::Vector3d truth = sc.views[2].p_cam_in_world;
    const double oracle = (solvePosition(rows, true_inliers).p_cur_in_world - truth).norm();
    EXPECT_LE((res.p_cur_in_world - truth).norm(), 1.05 * oracle + 1e-3) << "seed " << seed;
  }
  EXPECT_GE(cases, 15);
}

TEST(Mlesac, SameSeedSameBits) {
  CorrespondenceOptions o;
  o.outlier_fraction = 0.3;
  const auto sc = makeCorrespondences(o);
  const Eigen::Matrix3d R_hc = sc.views[0].R_world_cam.transpose() * sc.views[1].R_world_cam;
  TranslationMlesac a, b;
  const auto ra = a.estimateDirection(R_hc, sc.observations[0]);
  const auto rb = b.estimateDirection(R_hc, sc.observations[0]);
  EXPECT_EQ(ra.b_home_unit, rb.b_home_unit);
  EXPECT_EQ(ra.inlier, rb.inlier);
  EXPECT_EQ(ra.iterations, rb.iterations);
}

// --- OpenGV side by side -------------------------------------------------------------------

struct OpenGvData {
  opengv::bearingVectors_t f_home, f_cur;
  opengv::rotation_t R12;
};

OpenGvData toOpenGv(const synthetic::CorrespondenceScene& sc) {
  OpenGvData d;
  for (const auto& c : sc.observations[0]) {
    d.f_home.push_back(c.m_home.normalized());
    d.f_cur.push_back(c.m_cur.normalized());
  }
  d.R12 = sc.views[0].R_world_cam.transpose() * sc.views[1].R_world_cam;  // viewpoint 2 into 1
  return d;
}

TEST(OpenGvSideBySide, NoiseFreeTwoptAgreesWithOursUpToItsSign) {
  CorrespondenceOptions o;
  o.noise_px = 0.0;
  o.seed = 3;
  const auto sc = makeCorrespondences(o);
  auto d = toOpenGv(sc);
  opengv::relative_pose::CentralRelativeAdapter adapter(d.f_home, d.f_cur, d.R12);
  const Eigen::Vector3d t = opengv::relative_pose::twopt(adapter, true, 0, 1);
  const auto ours = solveBaselineDirection(d.R12, sc.observations[0]);
  EXPECT_LT(std::abs(std::abs(t.normalized().dot(ours.b_home_unit)) - 1.0), 1e-9);
}

TEST(OpenGvSideBySide, OursAtLeastAsAccurateOnTheExtremeDepthSet) {
  std::vector<double> err_ours, err_gv;
  int gv_sign_wrong = 0, ours_sign_wrong = 0;
  for (std::uint64_t seed = 1; seed <= 60; ++seed) {
    CorrespondenceOptions o;
    o.points_per_view = 150;
    o.noise_px = 0.5 + 0.5 * static_cast<double>(seed % 2);
    o.outlier_fraction = (seed % 3) * 0.1;  // 0, 10, 20 %
    o.min_depth_m = 3.0;
    o.max_depth_m = 5000.0;
    o.step_m = 0.5;
    o.seed = 900 + seed;
    const auto sc = makeCorrespondences(o);
    const Eigen::Vector3d b = (sc.views[0].R_world_cam.transpose() *
                               (sc.views[1].p_cam_in_world - sc.views[0].p_cam_in_world)).normalized();
    auto d = toOpenGv(sc);
    opengv::relative_pose::CentralRelativeAdapter adapter(d.f_home, d.f_cur, d.R12);
    using Problem = opengv::sac_problems::relative_pose::TranslationOnlySacProblem;
    opengv::sac::Ransac<Problem> ransac;
    ransac.sac_model_ = std::make_shared<Problem>(adapter, false);  // false: fixed seed
    const double f = o.camera.fx_px;
    ransac.threshold_ = 1.0 - std::cos(std::atan(2.0 / f));          // 2 px, in OpenGV's 1 - cos units
    ransac.max_iterations_ = 1000;
    ASSERT_TRUE(ransac.computeModel());
    const Eigen::Vector3d t_gv = ransac.model_coefficients_.col(3).normalized();
    TranslationMlesac mlesac;
    const auto ours = mlesac.estimateDirection(d.R12, sc.observations[0]);
    ASSERT_TRUE(ours.ok);
    err_gv.push_back(angleDeg(t_gv, b));
    err_ours.push_back(angleDeg(ours.b_home_unit, b));
    gv_sign_wrong += err_gv.back() > 90.0 ? 1 : 0;
    ours_sign_wrong += err_ours.back() > 90.0 ? 1 : 0;
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  auto mean = [](const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  std::printf("direction error (deg), 60 cases 3 m - 5 km, 0-20 %% outliers: ours median %.3f mean %.3f, "
              "OpenGV TranslationOnlySacProblem+Ransac median %.3f mean %.3f; sign wrong: ours %d, OpenGV %d\n",
              median(err_ours), mean(err_ours), median(err_gv), mean(err_gv), ours_sign_wrong, gv_sign_wrong);
  EXPECT_EQ(ours_sign_wrong, 0);
  EXPECT_LE(median(err_ours), median(err_gv));
  EXPECT_LE(mean(err_ours), mean(err_gv));
}

}  // namespace
}  // namespace tamar
