// Epipolar scores (paper eqs. 12-16) as free functions with optional analytic Jacobians.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tamar {

/// Eq. 15: cosine of the angle between the epipolar planes <m_home, b> and <R m_cur, b>, i.e. of
/// the projections p1 = P m_home, p2 = P R m_cur with P = I - b b^T (eq. 12-14), b unit, R = R_home_cur.
/// Near-zero b (pure rotation): the plain cosine between m_home and R m_cur, as the paper notes.
/// Angles above 90 deg (negative depth in exactly one view) give cos < 0.
double epipolarPlaneCosine(const Eigen::Vector3d& m_home, const Eigen::Matrix3d& R_home_cur,
                           const Eigen::Vector3d& m_cur, const Eigen::Vector3d& b_home);

/// Eq. 16 for one feature: r = m_cur^T R_world_cur^T [s_cur - s_home]x R_world_home m_home
///                           = (s_cur - s_home) . ((R_world_home m_home) x (R_world_cur m_cur)).
/// Jacobian (1x12) with respect to [dp_home, dtheta_home, dp_cur, dtheta_cur], positions perturbed
/// additively in world, rotations on the right (R = R_hat Exp(dtheta)).
double epipolarResidual(const Eigen::Matrix3d& R_world_home, const Eigen::Vector3d& p_home_in_world,
                        const Eigen::Matrix3d& R_world_cur, const Eigen::Vector3d& p_cur_in_world,
                        const Eigen::Vector3d& m_home, const Eigen::Vector3d& m_cur,
                        Eigen::Matrix<double, 1, 12>* J_res_poses = nullptr);

}  // namespace tamar
