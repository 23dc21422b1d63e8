// MLESAC (paper section III-B; Torr & Zisserman, CVIU 2000) for the translation with known rotation.
//
// Hypotheses come from minimal subsets of 3 features (eq. 11 rows); each is scored by the
// epipolar-plane misalignment angle phi = acos(eq. 15) of every feature under the mixture
//   p(phi) = gamma * halfnormal(phi; sigma) + (1 - gamma) * uniform(0, pi),
// the mixing weight gamma found by a few EM steps per hypothesis; the best log-likelihood wins.
// Inliers are the features with phi below the cut-off (between 3 and 7 deg, as the paper uses).
// The number of iterations adapts to the inlier ratio; the winner is re-estimated on all inliers.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <vector>

#include "tamar/estimator/translation_solver.hpp"

namespace tamar {

struct MlesacOptions {
  double cutoff_deg = 5.0;        ///< inlier cut-off on the plane misalignment angle, in [3, 7]
  double inlier_sigma_deg = 0.5;  ///< standard deviation of the inlier angle (deg), < cutoff_deg
  int min_iterations = 50;
  int max_iterations = 500;
  double confidence = 0.999;      ///< for the adaptive iteration count, in (0, 1)
  int em_iterations = 4;          ///< EM steps for the mixing weight per hypothesis
  /// Minimal subsets are drawn from features with at least this unrotated parallax (deg) when
  /// there are >= 8 of them. Distant features fit every hypothesis (their rows are ~0 and their
  /// planes agree for any baseline), so they neither make good samples nor tell how many samples
  /// are needed; they are still scored and classified. Beyond the paper (guided sampling).
  double min_sample_parallax_deg = 0.2;
  std::uint64_t seed = 1;         ///< std::mt19937_64 seed

  void validate() const;  ///< throws std::invalid_argument naming the field
};

struct MlesacResult {
  bool ok = false;
  Eigen::Vector3d p_cur_in_world = Eigen::Vector3d::Zero();  ///< multi-view mode
  Eigen::Vector3d b_home_unit = Eigen::Vector3d::Zero();     ///< first-pair mode (direction only)
  std::vector<char> inlier;       ///< per correspondence
  std::vector<double> angle_rad;  ///< per correspondence misalignment angle of the final estimate
  int inliers = 0;
  int iterations = 0;
  double log_likelihood = 0.0;
  double mixing_weight = 0.0;     ///< gamma of the winner
  double condition_number = 0.0;  ///< of the final inlier system
};

class TranslationMlesac {
 public:
  explicit TranslationMlesac(MlesacOptions options = {});

  /// Multi-view mode (several home views with known positions; scale-aware), optional prior.
  MlesacResult estimate(std::span<const KnownView> views, const Eigen::Matrix3d& R_world_cur,
                        std::span<const Correspondence> corrs, const TranslationRows& rows,
                        const std::optional<PositionPrior>& prior = std::nullopt);

  /// First-pair mode (one home view, homogeneous): the baseline direction, sign by cheirality
  /// vote over all features after the inlier re-estimate.
  MlesacResult estimateDirection(const Eigen::Matrix3d& R_home_cur, std::span<const Correspondence> corrs,
                                 double min_parallax_rad = 1e-4);

  const MlesacOptions& options() const { return options_; }

 private:
  /// Log-likelihood of the angles under the mixture; returns gamma through `gamma`.
  double score(const std::vector<double>& angles, double* gamma) const;
  bool sample3(const std::vector<int>& pool, int out[3]);
  int requiredIterations(double inlier_ratio) const;

  MlesacOptions options_;
  std::mt19937_64 rng_;
};

}  // namespace tamar
