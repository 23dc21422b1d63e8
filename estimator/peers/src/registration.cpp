#include "tamar/peers/registration.hpp"

#include <Eigen/Geometry>
#include <stdexcept>

namespace tamar::peers {

std::optional<MapToWorld> fitMapToWorld(const std::vector<Eigen::Vector3d>& map, const std::vector<Eigen::Vector3d>& world,
                                        int min_pairs, double min_extent, bool with_scale) {
  if (map.size() != world.size()) throw std::invalid_argument("fitMapToWorld: size mismatch");
  const auto n = static_cast<Eigen::Index>(map.size());
  if (n < std::max(min_pairs, 2)) return std::nullopt;
  Eigen::MatrixXd src(2, n), dst(2, n);  // dynamic: GCC 12 misreads Umeyama's fixed 2-row case
  for (Eigen::Index i = 0; i < n; ++i) {
    src.col(i) = map[static_cast<std::size_t>(i)].head<2>();
    dst.col(i) = world[static_cast<std::size_t>(i)].head<2>();
  }
  const Eigen::VectorXd mean = src.rowwise().mean();
  if ((src.colwise() - mean).colwise().norm().maxCoeff() < min_extent) return std::nullopt;
  const Eigen::MatrixXd T = Eigen::umeyama(src, dst, with_scale);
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
