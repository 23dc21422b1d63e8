#include "tamar/ours/information_budget.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <map>

namespace tamar::ours {
namespace {

/// d r / d p_cam (2x3) of r = f (pi(R^T (X - p)) - m); d r / d X = -(that).
Eigen::Matrix<double, 2, 3> positionJacobian(const peers::MapPose& pose, const Eigen::Vector3d& X, double f,
                                             Eigen::Vector2d* residual, const Eigen::Vector3d& m) {
  const Eigen::Vector3d x = pose.R_map_cam.transpose() * (X - pose.p_cam_in_map);
  Eigen::Matrix<double, 2, 3> dpi;
  dpi << 1.0 / x.z(), 0.0, -x.x() / (x.z() * x.z()), 0.0, 1.0 / x.z(), -x.y() / (x.z() * x.z());
  *residual = f * Eigen::Vector2d(x.x() / x.z() - m.x() / m.z(), x.y() / x.z() - m.y() / m.z());
  return -f * dpi * pose.R_map_cam.transpose();
}

/// The images' information on the free camera positions (3 per slot), points eliminated.
Eigen::MatrixXd imageInformation(const std::vector<peers::BaCamera>& cams, const std::vector<Eigen::Vector3d>& points,
                                 const std::vector<peers::BaObservation>& obs, const peers::BundleAdjustmentOptions& o,
                                 const std::vector<int>& slot, int N) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(N, N);
  // Per point, accumulate H_cc, H_cX, H_XX and eliminate X (Schur complement).
  std::map<int, std::vector<const peers::BaObservation*>> by_point;
  for (const auto& ob : obs) by_point[ob.point].push_back(&ob);
  for (const auto& [j, list] : by_point) {
    Eigen::Matrix3d H_XX = Eigen::Matrix3d::Zero();
    std::vector<std::pair<int, Eigen::Matrix3d>> H_cX;  // (slot, J_c^T J_X)
    for (const auto* ob : list) {
      const auto& cam = cams[static_cast<std::size_t>(ob->camera)];
      Eigen::Vector2d r;
      const Eigen::Matrix<double, 2, 3> Jc =
          positionJacobian(cam.pose, points[static_cast<std::size_t>(j)], o.focal_px, &r, ob->m);
      if (!Jc.allFinite() || !r.allFinite()) continue;
      const double e = r.norm();
      const double w = e <= o.huber_px ? 1.0 : o.huber_px / e;  // Huber's IRLS weight
      const Eigen::Matrix<double, 2, 3> Jx = -Jc;
      H_XX += w * Jx.transpose() * Jx;
      const int s = slot[static_cast<std::size_t>(ob->camera)];
      if (s < 0) continue;
      H.block<3, 3>(3 * s, 3 * s) += w * Jc.transpose() * Jc;
      H_cX.emplace_back(s, w * Jc.transpose() * Jx);
    }
    if (H_cX.empty() || std::abs(H_XX.determinant()) < 1e-18) continue;
    const Eigen::Matrix3d H_XX_inv = H_XX.inverse();
    for (const auto& [a, A] : H_cX)
      for (const auto& [b, B] : H_cX) H.block<3, 3>(3 * a, 3 * b) -= A * H_XX_inv * B.transpose();
  }
  return H;
}

/// The priors' information: positions (the GPS track) and the boat's dynamics (held cameras are constants).
Eigen::MatrixXd priorInformation(const std::vector<peers::BaCamera>& cams, const peers::BundleAdjustmentOptions& o,
                                 const std::vector<int>& slot, int N) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(N, N);
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const int s = slot[i];
    if (s >= 0 && cams[i].p_prior && cams[i].p_prior_sigma_m > 0.0)
      H.block<3, 3>(3 * s, 3 * s) += Eigen::Matrix3d::Identity() / (cams[i].p_prior_sigma_m * cams[i].p_prior_sigma_m);
    if (o.accel_sigma_mps2 > 0.0 && i >= 2 && cams[i - 2].t_s < cams[i - 1].t_s && cams[i - 1].t_s < cams[i].t_s) {
      const double ta = cams[i - 2].t_s, tb = cams[i - 1].t_s, tc = cams[i].t_s;
      const double w = 2.0 / (o.accel_sigma_mps2 * (tc - ta));
      const double c[3] = {w / (tb - ta), -w * (1.0 / (tb - ta) + 1.0 / (tc - tb)), w / (tc - tb)};
      const int sl[3] = {slot[i - 2], slot[i - 1], slot[i]};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          if (sl[a] >= 0 && sl[b] >= 0) H.block<3, 3>(3 * sl[a], 3 * sl[b]) += c[a] * c[b] * Eigen::Matrix3d::Identity();
    }
  }
  return H;
}

}  // namespace

std::optional<InformationShare> newestPositionShare(const std::vector<peers::BaCamera>& cams,
                                                    const std::vector<Eigen::Vector3d>& points,
                                                    const std::vector<peers::BaObservation>& obs,
                                                    const peers::BundleAdjustmentOptions& o,
                                                    const Eigen::Vector3d& direction_world) {
  if (cams.empty() || cams.back().fixed) return std::nullopt;
  // Free camera positions get consecutive 3-blocks.
  std::vector<int> slot(cams.size(), -1);
  int n = 0;
  for (std::size_t i = 0; i < cams.size(); ++i)
    if (!cams[i].fixed) slot[i] = n++;
  const int N = 3 * n;
  const Eigen::MatrixXd H_img = imageInformation(cams, points, obs, o, slot, N);
  const Eigen::MatrixXd H_pri = priorInformation(cams, o, slot, N);

  Eigen::Vector3d u = direction_world;
  u.z() = 0.0;
  if (!(u.norm() > 1e-9)) return std::nullopt;
  u.normalize();
  const Eigen::Vector3d v(-u.y(), u.x(), 0.0);
  const int last = 3 * slot.back();
  // Marginal information along a direction d of the newest position: 1 / (d^T Sigma d).
  auto marginal = [&](const Eigen::MatrixXd& H, const Eigen::Vector3d& d) -> double {
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
    if (ldlt.info() != Eigen::Success) return 0.0;
    Eigen::VectorXd e = Eigen::VectorXd::Zero(N);
    e.segment<3>(last) = d;
    const double var = e.dot(ldlt.solve(e));
    return var > 0.0 && std::isfinite(var) ? 1.0 / var : 0.0;
  };
  // A tiny ridge keeps a prior-free direction (e.g. no GPS in the outage) finite: it then has
  // almost no information from the priors, which is the truth.
  const Eigen::MatrixXd ridge = 1e-9 * Eigen::MatrixXd::Identity(N, N);
  const Eigen::MatrixXd H_all = H_img + H_pri + ridge;
  const double Ia = marginal(H_all, u), Ic = marginal(H_all, v);
  if (!(Ia > 0.0) || !(Ic > 0.0)) return std::nullopt;
  const double Pa = marginal(H_pri + ridge, u), Pc = marginal(H_pri + ridge, v);
  InformationShare s;
  s.along_images = std::clamp(1.0 - Pa / Ia, 0.0, 1.0);
  s.cross_images = std::clamp(1.0 - Pc / Ic, 0.0, 1.0);
  s.sigma_along_m = 1.0 / std::sqrt(Ia);
  s.sigma_cross_m = 1.0 / std::sqrt(Ic);
  return s;
}

}  // namespace tamar::ours
