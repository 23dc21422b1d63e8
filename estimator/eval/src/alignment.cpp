#include "tamar/eval/alignment.hpp"

#include <Eigen/Geometry>
#include <stdexcept>
#include <string>

namespace tamar::eval {

std::string_view toString(Alignment a) {
  switch (a) {
    case Alignment::kNone: return "none";
    case Alignment::kSe3: return "se3";
    case Alignment::kSim3: return "sim3";
  }
  return "unknown";
}

Alignment alignmentFromString(std::string_view text) {
  for (auto a : {Alignment::kNone, Alignment::kSe3, Alignment::kSim3})
    if (toString(a) == text) return a;
  throw std::invalid_argument("unknown alignment '" + std::string(text) + "' (none, se3, sim3)");
}

Similarity3 alignUmeyama(const Eigen::Matrix3Xd& p_est, const Eigen::Matrix3Xd& p_ref, Alignment alignment) {
  if (p_est.cols() != p_ref.cols())
    throw std::invalid_argument("alignUmeyama: " + std::to_string(p_est.cols()) + " estimate positions but " +
                                std::to_string(p_ref.cols()) + " reference positions");
  if (alignment == Alignment::kNone) return {};
  if (p_est.cols() < 3)
    throw std::invalid_argument("alignUmeyama: " + std::string(toString(alignment)) + " needs at least 3 pairs, got " +
                                std::to_string(p_est.cols()));
  // Umeyama (1991): T = argmin sum |p_ref - (c R p_est + t)|^2; Eigen returns [cR t; 0 1].
  const Eigen::Matrix4d T = Eigen::umeyama(p_est, p_ref, alignment == Alignment::kSim3);
  Similarity3 s;
  s.scale = T.block<3, 1>(0, 0).norm();
  s.R_ref_est = T.block<3, 3>(0, 0) / s.scale;
  s.t_ref_est_m = T.block<3, 1>(0, 3);
  if (alignment == Alignment::kSe3) s.scale = 1.0;
  return s;
}

}  // namespace tamar::eval
