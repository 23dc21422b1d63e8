// The paper's evaluation (sec. IV-A, eq. 17-19): Catmull-Rom splines through the reference (GPS)
// and the estimate (VO) positions in the horizontal plane, both re-parametrised by arc length on a
// common u in [0, 1]; the least-squares 2D affine map A from estimate to reference over n uniform
// samples u_k = k / (n - 1) [eq. 19]; the position errors |A v(u_k) - g(u_k)| (m) at the samples.
//
// A similarity (rotation, uniform scale, shift) keeps arc-length fractions, so an estimate that
// differs from the reference by a similarity gives ~0 error. A general affine map changes them:
// the fit still absorbs the map, but points no longer correspond exactly, and the residual
// error is reported, not hidden (`affine_anisotropy` says how far A is from a similarity).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <vector>

#include "tamar/eval/catmull_rom.hpp"
#include "tamar/eval/statistics.hpp"
#include "tamar/eval/trajectory.hpp"

namespace tamar::eval {

struct PaperMetricOptions {
  std::size_t samples = 1000;        ///< n in eq. 19, >= 3
  CatmullRomOptions spline;          ///< both splines
  std::size_t histogram_bins = 30;   ///< for the error distribution

  void validate() const;
};

struct PaperMetricResult {
  std::size_t n = 0;                           ///< samples
  Eigen::Matrix<double, 2, 3> A_ref_est;       ///< [M | t]: g ~ M v + t (eq. 19), in the input frame
  double affine_scale = 0.0;                   ///< sqrt(|det M|)
  double affine_anisotropy = 0.0;              ///< sigma_max / sigma_min of M; 1 for a similarity
  double reference_length_m = 0.0;             ///< arc length of g
  double estimate_length_m = 0.0;              ///< arc length of v (estimate units)
  std::size_t reference_points = 0, estimate_points = 0;
  std::size_t reference_points_dropped = 0, estimate_points_dropped = 0;  ///< repeated points

  std::vector<double> u;                        ///< k / (n - 1)
  std::vector<double> distance_m;               ///< u * reference length: distance travelled
  std::vector<Eigen::Vector2d> reference_xy_m;  ///< g(t_g(u_k))
  std::vector<Eigen::Vector2d> estimate_xy;     ///< v(t_v(u_k)), before the map
  std::vector<Eigen::Vector2d> estimate_aligned_xy_m;  ///< A v(t_v(u_k))
  std::vector<double> error_m;                  ///< |A v - g|

  ErrorStats stats;     ///< of error_m
  ChiSquareFit fit;     ///< of error_m
  Histogram histogram;  ///< of error_m
};

/// Throws std::invalid_argument when either curve has fewer than 2 distinct points.
PaperMetricResult evaluatePaperMetric(const std::vector<Eigen::Vector2d>& reference_xy_m,
                                      const std::vector<Eigen::Vector2d>& estimate_xy,
                                      const PaperMetricOptions& options);

/// Same on trajectories (x, y of the positions). When both have timestamps, both are first
/// cropped to the time interval they share (and to `window` when given), so the two curves
/// describe the same journey.
PaperMetricResult evaluatePaperMetric(const Trajectory& reference, const Trajectory& estimate,
                                      const PaperMetricOptions& options,
                                      const std::optional<TimeWindow>& window = std::nullopt);

/// The least-squares 2D affine map [M | t] taking `from` onto `to` (eq. 19), solved directly
/// (centred coordinates, column-pivoting QR). Throws std::invalid_argument on size mismatch or
/// fewer than 3 points.
Eigen::Matrix<double, 2, 3> fitAffine2d(const std::vector<Eigen::Vector2d>& from,
                                        const std::vector<Eigen::Vector2d>& to);

}  // namespace tamar::eval
