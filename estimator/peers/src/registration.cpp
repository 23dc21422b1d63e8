#include "tamar/peers/registration.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>

namespace tamar::peers {
namespace {
/// Umeyama's similarity (Umeyama 1991, eqs. 40-42) with weighted means and covariance: the
/// minimiser of sum_i w_i |dst_i - (s R src_i + t)|^2. Written by hand because Eigen::umeyama
/// takes no weights; with equal weights it is the same closed form (tested against it).
Eigen::Matrix3d weightedUmeyama2d(const Eigen::MatrixXd& src, const Eigen::MatrixXd& dst, const Eigen::VectorXd& w,
                                  bool with_scale) {
  const double W = w.sum();
  const Eigen::Vector2d mu_s = src * w / W, mu_d = dst * w / W;
  const Eigen::MatrixXd cs = src.colwise() - mu_s, cd = dst.colwise() - mu_d;
  const Eigen::Matrix2d sigma = cd * w.asDiagonal() * cs.transpose() / W;
  const double var_s = (cs.array().square().colwise().sum().transpose() * w.array()).sum() / W;
  Eigen::JacobiSVD<Eigen::Matrix2d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector2d S = Eigen::Vector2d::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) S(1) = -1.0;
  const Eigen::Matrix2d R = svd.matrixU() * S.asDiagonal() * svd.matrixV().transpose();
  const double c = with_scale && var_s > 0.0 ? svd.singularValues().dot(S) / var_s : 1.0;
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  T.topLeftCorner<2, 2>() = c * R;
  T.topRightCorner<2, 1>() = mu_d - c * R * mu_s;
  return T;
}
}  // namespace

std::optional<MapToWorld> fitMapToWorld(const std::vector<Eigen::Vector3d>& map, const std::vector<Eigen::Vector3d>& world,
                                        int min_pairs, double min_extent, bool with_scale,
                                        const std::vector<double>& weights) {
  if (map.size() != world.size()) throw std::invalid_argument("fitMapToWorld: size mismatch");
  if (!weights.empty() && weights.size() != map.size()) throw std::invalid_argument("fitMapToWorld: weights size mismatch");
  for (const double w : weights)
    if (!(w > 0.0) || !std::isfinite(w)) throw std::invalid_argument("fitMapToWorld: weights must be finite and > 0");
  const auto n = static_cast<Eigen::Index>(map.size());
  if (n < std::max(min_pairs, 2)) return std::nullopt;
  Eigen::MatrixXd src(2, n), dst(2, n);  // dynamic: GCC 12 misreads Umeyama's fixed 2-row case
  for (Eigen::Index i = 0; i < n; ++i) {
    src.col(i) = map[static_cast<std::size_t>(i)].head<2>();
    dst.col(i) = world[static_cast<std::size_t>(i)].head<2>();
  }
  const Eigen::VectorXd mean = src.rowwise().mean();
  if ((src.colwise() - mean).colwise().norm().maxCoeff() < min_extent) return std::nullopt;
  const Eigen::MatrixXd T =
      weights.empty() ? Eigen::MatrixXd(Eigen::umeyama(src, dst, with_scale))
                      : Eigen::MatrixXd(weightedUmeyama2d(src, dst, Eigen::Map<const Eigen::VectorXd>(weights.data(), n), with_scale));
  const Eigen::Matrix2d sR = T.topLeftCorner(2, 2);
  const double s = std::sqrt(std::abs(sR.determinant()));
  if (!(s > 0.0) || !std::isfinite(s) || sR.determinant() < 0.0) return std::nullopt;
  MapToWorld out;
  out.scale = s;
  out.R_world_map.topLeftCorner<2, 2>() = sR / s;
  out.t_world_m.head<2>() = T.topRightCorner(2, 1);
  double dz = 0.0;
  for (Eigen::Index i = 0; i < n; ++i)
    dz += world[static_cast<std::size_t>(i)].z() - s * map[static_cast<std::size_t>(i)].z();
  out.t_world_m.z() = dz / static_cast<double>(n);
  return out;
}

}  // namespace tamar::peers
