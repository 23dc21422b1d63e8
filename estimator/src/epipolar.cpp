#include "tamar/estimator/epipolar.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "tamar/estimator/so3.hpp"

namespace tamar {

double epipolarPlaneCosine(const Eigen::Vector3d& m1, const Eigen::Matrix3d& R, const Eigen::Vector3d& m2,
                           const Eigen::Vector3d& b) {
  const Eigen::Vector3d r2 = R * m2;
  const double bn = b.norm();
  if (bn < 1e-12) return m1.dot(r2) / (m1.norm() * r2.norm());
  const Eigen::Vector3d u = b / bn;
  const Eigen::Vector3d p1 = m1 - u * u.dot(m1);  // eq. 13
  const Eigen::Vector3d p2 = r2 - u * u.dot(r2);  // eq. 14
  const double d = p1.norm() * p2.norm();
  if (!(d > 1e-300)) return -1.0;  // a ray along the baseline: no plane, scored as worst
  return p1.dot(p2) / d;           // eq. 15
}

double epipolarResidual(const Eigen::Matrix3d& R_wh, const Eigen::Vector3d& p_h, const Eigen::Matrix3d& R_wc,
                        const Eigen::Vector3d& p_c, const Eigen::Vector3d& m_h, const Eigen::Vector3d& m_c,
                        Eigen::Matrix<double, 1, 12>* J) {
  const Eigen::Vector3d u = R_wh * m_h;
  const Eigen::Vector3d v = R_wc * m_c;
  const Eigen::Vector3d d = p_c - p_h;
  const Eigen::Vector3d g = u.cross(v);
  if (J) {
    // r = d . (u x v); du = -R_wh [m_h]x dth_h; dv = -R_wc [m_c]x dth_c.
    // d(u x v) = du x v + u x dv = -[v]x du + [u]x dv.
    J->block<1, 3>(0, 0) = -g.transpose();
    J->block<1, 3>(0, 3) = d.transpose() * skew(v) * R_wh * skew(m_h);
    J->block<1, 3>(0, 6) = g.transpose();
    J->block<1, 3>(0, 9) = -d.transpose() * skew(u) * R_wc * skew(m_c);
  }
  return d.dot(g);
}

}  // namespace tamar
