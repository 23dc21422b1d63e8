#include "tamar/eval/paper_metric.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <stdexcept>
#include <string>

namespace tamar::eval {

void PaperMetricOptions::validate() const {
  if (samples < 3) throw std::invalid_argument("PaperMetricOptions.samples must be >= 3");
  if (histogram_bins == 0) throw std::invalid_argument("PaperMetricOptions.histogram_bins must be > 0");
  spline.validate();
}

Eigen::Matrix<double, 2, 3> fitAffine2d(const std::vector<Eigen::Vector2d>& from, const std::vector<Eigen::Vector2d>& to) {
  if (from.size() != to.size())
    throw std::invalid_argument("fitAffine2d: " + std::to_string(from.size()) + " source but " + std::to_string(to.size()) +
                                " target points");
  if (from.size() < 3) throw std::invalid_argument("fitAffine2d: needs at least 3 points");
  // Eq. 19: min_A sum_k |A [v_k; 1] - g_k|^2, an ordinary linear least-squares problem with the
  // design matrix rows [v_k^T 1] and two right-hand sides (the x and y of g_k). Coordinates are
  // centred first so that georeferenced (UTM, ~5e6 m) inputs keep their precision.
  const auto n = static_cast<Eigen::Index>(from.size());
  Eigen::Vector2d c_from = Eigen::Vector2d::Zero(), c_to = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < from.size(); ++k) {
    c_from += from[k];
    c_to += to[k];
  }
  c_from /= static_cast<double>(n);
  c_to /= static_cast<double>(n);
  Eigen::MatrixX3d D(n, 3);
  Eigen::MatrixX2d G(n, 2);
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    D.row(k) << (from[ku] - c_from).transpose(), 1.0;
    G.row(k) = (to[ku] - c_to).transpose();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixX3d> qr(D);
  if (qr.rank() < 3)
    throw std::invalid_argument("fitAffine2d: the source points are collinear; a 2D affine map is not determined");
  const Eigen::Matrix<double, 3, 2> X = qr.solve(G);  // [M^T; t_c^T] in centred coordinates
  Eigen::Matrix<double, 2, 3> A;
  A.block<2, 2>(0, 0) = X.topRows<2>().transpose();
  // g - c_to = M (v - c_from) + t_c  =>  g = M v + (c_to + t_c - M c_from).
  A.col(2) = c_to + X.row(2).transpose() - A.block<2, 2>(0, 0) * c_from;
  return A;
}

PaperMetricResult evaluatePaperMetric(const std::vector<Eigen::Vector2d>& reference_xy_m,
                                      const std::vector<Eigen::Vector2d>& estimate_xy,
                                      const PaperMetricOptions& options) {
  options.validate();
  const CatmullRomSpline g(reference_xy_m, options.spline);
  const CatmullRomSpline v(estimate_xy, options.spline);
  PaperMetricResult r;
  r.n = options.samples;
  r.reference_length_m = g.length();
  r.estimate_length_m = v.length();
  r.reference_points = reference_xy_m.size();
  r.estimate_points = estimate_xy.size();
  r.reference_points_dropped = g.droppedPoints();
  r.estimate_points_dropped = v.droppedPoints();
  // Common parameter u = fraction of arc length on either curve (eq. 17-18), n uniform samples.
  for (std::size_t k = 0; k < r.n; ++k) {
    const double u = static_cast<double>(k) / static_cast<double>(r.n - 1);
    r.u.push_back(u);
    r.distance_m.push_back(u * g.length());
    r.reference_xy_m.push_back(g.positionAtFraction(u));
    r.estimate_xy.push_back(v.positionAtFraction(u));
  }
  r.A_ref_est = fitAffine2d(r.estimate_xy, r.reference_xy_m);  // eq. 19
  const Eigen::Matrix2d M = r.A_ref_est.block<2, 2>(0, 0);
  const Eigen::JacobiSVD<Eigen::Matrix2d> svd(M);
  r.affine_scale = std::sqrt(std::abs(M.determinant()));
  r.affine_anisotropy = svd.singularValues()(1) > 0.0 ? svd.singularValues()(0) / svd.singularValues()(1) : INFINITY;
  for (std::size_t k = 0; k < r.n; ++k) {
    const Eigen::Vector2d a = M * r.estimate_xy[k] + r.A_ref_est.col(2);
    r.estimate_aligned_xy_m.push_back(a);
    r.error_m.push_back((a - r.reference_xy_m[k]).norm());
  }
  r.stats = computeErrorStats(r.error_m);
  r.fit = fitChiSquare(r.error_m);
  r.histogram = makeHistogram(r.error_m, options.histogram_bins);
  return r;
}

PaperMetricResult evaluatePaperMetric(const Trajectory& reference, const Trajectory& estimate,
                                      const PaperMetricOptions& options, const std::optional<TimeWindow>& window) {
  Trajectory ref = reference, est = estimate;
  if (ref.has_timestamps && est.has_timestamps) {
    auto common = commonTimeInterval(ref, est);
    if (!common)
      throw std::invalid_argument("paper metric: '" + ref.source + "' and '" + est.source + "' do not overlap in time");
    if (window) {
      common->begin_ns = std::max(common->begin_ns, window->begin_ns);
      common->end_ns = std::min(common->end_ns, window->end_ns);
      if (common->end_ns <= common->begin_ns)
        throw std::invalid_argument("paper metric: the window does not overlap the trajectories' common time");
    }
    ref = cropToWindow(ref, *common);
    est = cropToWindow(est, *common);
  } else if (window) {
    throw std::invalid_argument("paper metric: a time window needs timestamps in both trajectories");
  }
  auto xy = [](const Trajectory& t) {
    std::vector<Eigen::Vector2d> out;
    out.reserve(t.poses.size());
    for (const auto& p : t.poses) out.push_back(p.p_body_in_world_m.head<2>());
    return out;
  };
  return evaluatePaperMetric(xy(ref), xy(est), options);
}

}  // namespace tamar::eval
