// Two-view relative motion of the peer estimators (the field's baselines we compare against),
// between two keyframes. Frames: `prev` and `cur` are camera optical frames (docs/conventions.md);
// m = (x/z, y/z, 1) are undistorted normalised projections.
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
  std::vector<char> inlier;  ///< per correspondence: consistent with the motion
};

struct EssentialOptions {
  double threshold_px = 1.0;     ///< RANSAC threshold on the Sampson distance (pixels)
  double focal_px = 660.0;       ///< to express the threshold in normalised units
  double confidence = 0.999;
  int max_iterations = 1000;
  int min_inliers = 8;
  /// cv::recoverPose's cheirality test keeps only points nearer than this many baselines.
  /// OpenCV's default (50) is 75 m at a 1.5 m keyframe baseline and would drop half the shore;
  /// 1e4 baselines (15 km) keeps every real point, distant hills included.
  double distance_thresh_baselines = 1e4;
  void validate() const;
};

/// OpenCV findEssentialMat (5-point, RANSAC) + recoverPose (cheirality, with an explicit
/// distanceThresh) on normalised projections. Rotation and direction come from vision alone: the
/// classic monocular baseline. nullopt when too few correspondences or inliers.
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
/// is given (from the gyro), the translation direction comes from 2-point samples, then is refit
/// on all inliers with the rotation held. Seeded deterministically (OpenGV's fixed seed).
std::optional<RelativeMotion> translationOnlyRelativeMotion(const std::vector<Eigen::Vector3d>& m_prev,
                                                            const std::vector<Eigen::Vector3d>& m_cur,
                                                            const Eigen::Matrix3d& R_prev_cur,
                                                            const TranslationOnlyOptions& options);

}  // namespace tamar::peers
