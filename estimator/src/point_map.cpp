#include "tamar/estimator/point_map.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace tamar {

std::optional<Eigen::Vector3d> triangulateMidpoint(const Eigen::Vector3d& oa, const Eigen::Vector3d& da_in,
                                                   const Eigen::Vector3d& ob, const Eigen::Vector3d& db_in,
                                                   double min_parallax_rad) {
  const Eigen::Vector3d da = da_in.normalized(), db = db_in.normalized();
  if (da.cross(db).norm() < std::sin(min_parallax_rad)) return std::nullopt;
  // Minimise |oa + s da - (ob + u db)|^2 over (s, u).
  Eigen::Matrix2d A;
  A << 1.0, -da.dot(db), da.dot(db), -1.0;
  const Eigen::Vector2d rhs((ob - oa).dot(da), (ob - oa).dot(db));
  const Eigen::Vector2d su = A.partialPivLu().solve(rhs);
  if (!(su(0) > 0.0) || !(su(1) > 0.0) || !su.allFinite()) return std::nullopt;
  return Eigen::Vector3d(0.5 * (oa + su(0) * da + ob + su(1) * db));
}

void writePly(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& points) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("writePly: cannot open '" + path.string() + "': " + std::strerror(errno));
  out << "ply\nformat ascii 1.0\ncomment tamar viewing-only map (world ENU, m)\nelement vertex " << points.size()
      << "\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
  out.precision(9);
  for (const auto& p : points) out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  if (!out) throw std::runtime_error("writePly: write failed for '" + path.string() + "'");
}

}  // namespace tamar
