#include "tamar/estimator/camera_model.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>

namespace tamar {

void PinholeRadtan::validate() const {
  auto bad = [](const std::string& what) { throw std::invalid_argument("camera intrinsics: " + what); };
  if (width_px <= 0 || height_px <= 0) bad("width_px and height_px must be > 0");
  if (!(fx_px > 0.0) || !(fy_px > 0.0) || !std::isfinite(fx_px) || !std::isfinite(fy_px))
    bad("fx_px and fy_px must be finite and > 0");
  if (!std::isfinite(cx_px) || !std::isfinite(cy_px)) bad("cx_px and cy_px must be finite");
  for (double d : {k1, k2, p1, p2})
    if (!std::isfinite(d) || std::abs(d) > 10.0) bad("distortion coefficients must be finite and |c| <= 10");
}

Eigen::Vector2d PinholeRadtan::distort(const Eigen::Vector2d& m) const {
  const double x = m.x(), y = m.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Vector2d PinholeRadtan::undistort(const Eigen::Vector2d& md) const {
  // Gauss-Newton on distort(m) = md, starting at md; the Jacobian is analytic.
  Eigen::Vector2d m = md;
  for (int it = 0; it < 20; ++it) {
    const double x = m.x(), y = m.y();
    const double r2 = x * x + y * y;
    const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
    const double dradial = k1 + 2.0 * k2 * r2;  // d radial / d r2
    Eigen::Matrix2d J;
    J(0, 0) = radial + x * dradial * 2.0 * x + 2.0 * p1 * y + p2 * 6.0 * x;
    J(0, 1) = x * dradial * 2.0 * y + 2.0 * p1 * x + p2 * 2.0 * y;
    J(1, 0) = y * dradial * 2.0 * x + p1 * 2.0 * x + 2.0 * p2 * y;
    J(1, 1) = radial + y * dradial * 2.0 * y + p1 * 6.0 * y + 2.0 * p2 * x;
    const Eigen::Vector2d r = distort(m) - md;
    const Eigen::Vector2d step = J.partialPivLu().solve(r);
    m -= step;
    if (step.squaredNorm() < 1e-30) break;
  }
  return m;
}

std::optional<Eigen::Vector2d> PinholeRadtan::project(const Eigen::Vector3d& p) const {
  if (!(p.z() > 0.0)) return std::nullopt;
  const Eigen::Vector2d md = distort(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
  return Eigen::Vector2d(fx_px * md.x() + cx_px, fy_px * md.y() + cy_px);
}

Eigen::Vector3d PinholeRadtan::unproject(const Eigen::Vector2d& px) const {
  const Eigen::Vector2d md((px.x() - cx_px) / fx_px, (px.y() - cy_px) / fy_px);
  const Eigen::Vector2d m = undistort(md);
  return {m.x(), m.y(), 1.0};
}

bool PinholeRadtan::inImage(const Eigen::Vector2d& px, double border) const {
  return px.x() >= -0.5 + border && px.y() >= -0.5 + border && px.x() <= width_px - 0.5 - border &&
         px.y() <= height_px - 0.5 - border;
}

PinholeRadtan flea3Default() {
  PinholeRadtan c;
  c.width_px = 800;
  c.height_px = 600;
  c.fx_px = 660.0;
  c.fy_px = 660.0;
  c.cx_px = 401.3;
  c.cy_px = 296.8;
  c.k1 = -0.21;
  c.k2 = 0.045;
  c.p1 = 0.0004;
  c.p2 = -0.0002;
  return c;
}

}  // namespace tamar
