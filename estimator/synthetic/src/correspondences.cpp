#include "tamar/synthetic/correspondences.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <stdexcept>

#include "tamar/estimator/epipolar.hpp"
#include "tamar/estimator/so3.hpp"

namespace tamar::synthetic {

void CorrespondenceOptions::validate() const {
  auto bad = [](const char* f, const char* why) {
    throw std::invalid_argument(std::string("CorrespondenceOptions.") + f + " " + why);
  };
  if (points_per_view < 3) bad("points_per_view", "must be >= 3");
  if (views_after_home < 1 || views_after_home > 3) bad("views_after_home", "must be in [1, 3]");
  if (!(min_depth_m > 0.0) || !(max_depth_m >= min_depth_m)) bad("min_depth_m/max_depth_m", "need 0 < min <= max");
  if (!(noise_px >= 0.0)) bad("noise_px", "must be >= 0");
  if (!(outlier_fraction >= 0.0 && outlier_fraction <= 0.5)) bad("outlier_fraction", "must be in [0, 0.5]");
  if (!(step_m > 0.0)) bad("step_m", "must be > 0");
  if (!(max_rotation_rad >= 0.0 && max_rotation_rad < 0.5)) bad("max_rotation_rad", "must be in [0, 0.5)");
  camera.validate();
}

namespace {

/// An outlier's ray in the current view: a random pixel, kept only when it is clearly off its
/// true epipolar plane (an outlier that satisfies the epipolar constraint is invisible to any
/// two-view method); nullopt after 1000 tries.
std::optional<Eigen::Vector3d> offPlaneRay(const CorrespondenceOptions& o, const KnownView& vh, const KnownView& vc,
                                           const Eigen::Vector3d& m_h, std::mt19937_64& rng,
                                           std::uniform_real_distribution<double>& U) {
  const PinholeRadtan& cam = o.camera;
  const Eigen::Matrix3d R_hc = vh.R_world_cam.transpose() * vc.R_world_cam;
  const Eigen::Vector3d b_home = vh.R_world_cam.transpose() * (vc.p_cam_in_world - vh.p_cam_in_world);
  Eigen::Vector3d m_bad;
  bool found = false;
  for (int t = 0; t < 1000 && !found; ++t) {
    m_bad = cam.unproject(Eigen::Vector2d(U(rng) * (cam.width_px - 1), U(rng) * (cam.height_px - 1)));
    const double ang = std::acos(std::clamp(epipolarPlaneCosine(m_h, R_hc, m_bad, b_home), -1.0, 1.0));
    found = ang > o.min_outlier_angle_deg * M_PI / 180.0;
  }
  if (!found) return std::nullopt;
  return m_bad;
}

}  // namespace

CorrespondenceScene makeCorrespondences(const CorrespondenceOptions& o) {
  o.validate();
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> N(0.0, 1.0);
  const PinholeRadtan& cam = o.camera;
  CorrespondenceScene sc;
  // Camera 0: a side-looking camera; world axes are arbitrary here (a random rotation) so that no
  // code can lean on an identity.
  KnownView v0;
  v0.R_world_cam = so3Exp(Eigen::Vector3d(N(rng), N(rng), N(rng)) * 0.7);
  v0.p_cam_in_world = Eigen::Vector3d(N(rng), N(rng), N(rng)) * 10.0;
  sc.views.push_back(v0);
  const double dir = U(rng) < 0.5 ? 1.0 : -1.0;  // forward is +x or -x of the camera
  for (int k = 1; k <= o.views_after_home; ++k) {
    const KnownView& prev = sc.views.back();
    KnownView v;
    Eigen::Vector3d axis(N(rng), N(rng), N(rng));
    v.R_world_cam = prev.R_world_cam * so3Exp(axis.normalized() * o.max_rotation_rad * U(rng));
    Eigen::Vector3d step_cam(dir, o.lateral_fraction * (2.0 * U(rng) - 1.0), o.lateral_fraction * (2.0 * U(rng) - 1.0));
    step_cam *= o.step_m / step_cam.norm();
    if (o.pure_rotation) step_cam.setZero();
    v.p_cam_in_world = prev.p_cam_in_world + sc.views[0].R_world_cam * step_cam;
    sc.views.push_back(v);
  }
  auto noisyM = [&](const Eigen::Vector2d& px) {
    return cam.unproject(px + Eigen::Vector2d(N(rng), N(rng)) * o.noise_px);
  };
  for (int k = 1; k <= o.views_after_home; ++k) {
    const KnownView& vc = sc.views[static_cast<std::size_t>(k)];
    std::vector<Correspondence> obs;
    std::vector<char> out;
    std::vector<double> depth;
    const int n_out = static_cast<int>(std::lround(o.outlier_fraction * o.points_per_view));
    int attempts = 0;
    while (static_cast<int>(obs.size()) < o.points_per_view) {
      if (++attempts > 1000000) throw std::runtime_error("makeCorrespondences: cannot place visible points");
      const int h = o.random_homes ? static_cast<int>(U(rng) * k) : 0;
      const KnownView& vh = sc.views[static_cast<std::size_t>(h)];
      const Eigen::Vector2d px_h(U(rng) * (cam.width_px - 1), U(rng) * (cam.height_px - 1));
      const Eigen::Vector3d m_h = cam.unproject(px_h);
      const double z = o.min_depth_m * std::pow(o.max_depth_m / o.min_depth_m, U(rng));
      const Eigen::Vector3d X_world = vh.R_world_cam * (z * m_h) + vh.p_cam_in_world;
      const Eigen::Vector3d X_cur = vc.R_world_cam.transpose() * (X_world - vc.p_cam_in_world);
      const auto px_c = cam.project(X_cur);
      if (!px_c || !cam.inImage(*px_c, 1.0)) continue;
      Correspondence c;
      c.home = h;
      c.m_home = noisyM(px_h);
      const bool outlier = static_cast<int>(std::count(out.begin(), out.end(), 1)) < n_out;
      if (outlier) {
        const auto m_bad = offPlaneRay(o, vh, vc, m_h, rng, U);
        if (!m_bad) continue;
        c.m_cur = *m_bad;
      } else {
        c.m_cur = noisyM(*px_c);
      }
      obs.push_back(c);
      out.push_back(outlier ? 1 : 0);
      depth.push_back(z);
    }
    // Shuffle so outliers are not first (seeded).
    std::vector<std::size_t> idx(obs.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::shuffle(idx.begin(), idx.end(), rng);
    std::vector<Correspondence> o2;
    std::vector<char> out2;
    std::vector<double> d2;
    for (auto i : idx) {
      o2.push_back(obs[i]);
      out2.push_back(out[i]);
      d2.push_back(depth[i]);
    }
    sc.observations.push_back(std::move(o2));
    sc.is_outlier.push_back(std::move(out2));
    sc.depth_m.push_back(std::move(d2));
  }
  return sc;
}

}  // namespace tamar::synthetic
