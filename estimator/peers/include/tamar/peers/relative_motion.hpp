// Two-view relative motion of the peer estimators (the field's baselines we compare against).
// Frames: `prev` and `cur` are camera optical frames at two frames (docs/conventions.md).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

namespace tamar::peers {

struct RelativeMotion {
  Eigen::Matrix3d R_prev_cur = Eigen::Matrix3d::Identity();    ///< rotation of cur in prev
  Eigen::Vector3d p_cur_in_prev_dir = Eigen::Vector3d::Zero();  ///< unit baseline direction, in prev
  int inliers = 0;
};

struct EssentialOptions {
  double threshold_px = 1.0;     ///< RANSAC threshold on the Sampson distance (pixels)
  double focal_px = 660.0;       ///< to express the threshold in normalised units
  double confidence = 0.999;
  int max_iterations = 1000;
  int min_inliers = 8;
  void validate() const;
};

/// OpenCV findEssentialMat (5-point, RANSAC) + recoverPose (cheirality) on normalised
/// projections m = (x/z, y/z, 1). Rotation and direction come from vision alone: the classic
/// monocular baseline. nullopt when too few correspondences or inliers.
std::optional<RelativeMotion> essentialRelativeMotion(const std::vector<Eigen::Vector3d>& m_prev,
                                                      const std::vector<Eigen::Vector3d>& m_cur,
                                                      const EssentialOptions& options);

struct TranslationOnlyOptions {
  double threshold_px = 1.5;     ///< reprojection threshold (pixels), turned into 1 - cos units
  double focal_px = 660.0;
  double probability = 0.995;
  int max_iterations = 1000;
  int min_inliers = 6;
  void validate() const;
};

/// OpenGV's TranslationOnlySacProblem + Ransac (as Kimera-VIO's mono front end): the rotation
/// is given (from the gyro), the translation direction comes from 2-point samples. The RANSAC
/// model itself is used (its optimizeModelCoefficients would refine the rotation too). Seeded
/// deterministically (OpenGV's fixed seed).
std::optional<RelativeMotion> translationOnlyRelativeMotion(const std::vector<Eigen::Vector3d>& m_prev,
                                                            const std::vector<Eigen::Vector3d>& m_cur,
                                                            const Eigen::Matrix3d& R_prev_cur,
                                                            const TranslationOnlyOptions& options);

}  // namespace tamar::peers
