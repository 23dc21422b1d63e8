// Aligning an estimate to a reference: Umeyama's closed-form least squares (Eigen::umeyama),
// rigid (SE(3)) or with scale (Sim(3)).
#pragma once

#include <Eigen/Core>
#include <string_view>

namespace tamar::eval {

enum class Alignment { kNone, kSe3, kSim3 };
std::string_view toString(Alignment a);
/// "none", "se3", "sim3"; throws std::invalid_argument naming the text otherwise.
Alignment alignmentFromString(std::string_view text);

/// p_ref = scale * R_ref_est * p_est + t_ref_est_m.
struct Similarity3 {
  Eigen::Matrix3d R_ref_est = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_ref_est_m = Eigen::Vector3d::Zero();
  double scale = 1.0;

  Eigen::Vector3d apply(const Eigen::Vector3d& p_est) const { return scale * (R_ref_est * p_est) + t_ref_est_m; }
};

/// The transform minimising sum_k |p_ref_k - T(p_est_k)|^2 (Umeyama 1991), column k of each
/// matrix being one associated pair. kNone gives the identity. Throws std::invalid_argument when
/// the sizes differ or there are fewer than 3 pairs for kSe3/kSim3.
Similarity3 alignUmeyama(const Eigen::Matrix3Xd& p_est, const Eigen::Matrix3Xd& p_ref, Alignment alignment);

}  // namespace tamar::eval
