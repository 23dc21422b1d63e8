#include "tamar/eval/catmull_rom.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace tamar::eval {
namespace {

// 5-point Gauss-Legendre rule on [-1, 1] (exact for polynomials of degree <= 9).
constexpr std::array<double, 5> kGlNodes = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                                            0.9061798459386640};
constexpr std::array<double, 5> kGlWeights = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                                              0.2369268850561891, 0.2369268850561891};
constexpr int kMaxDepth = 30;
constexpr double kMaxCoordinateM = 1e12;  // beyond it, squared distances lose all precision
// A relative tolerance below a few hundred ulps cannot be met by a sum of 10 terms: clamp to it.
constexpr double kToleranceFloor = 256.0 * std::numeric_limits<double>::epsilon();

}  // namespace

void CatmullRomOptions::validate() const {
  if (!(alpha >= 0.0 && alpha <= 1.0)) throw std::invalid_argument("CatmullRomOptions.alpha must be in [0, 1]");
  if (!(min_point_spacing_m > 0.0) || !std::isfinite(min_point_spacing_m))
    throw std::invalid_argument("CatmullRomOptions.min_point_spacing_m must be finite and > 0");
  if (!(quadrature_relative_tolerance > 0.0 && quadrature_relative_tolerance < 1.0))
    throw std::invalid_argument("CatmullRomOptions.quadrature_relative_tolerance must be in (0, 1)");
  if (max_quadrature_panels < 2) throw std::invalid_argument("CatmullRomOptions.max_quadrature_panels must be >= 2");
}

CatmullRomSpline::CatmullRomSpline(const std::vector<Eigen::Vector2d>& points, const CatmullRomOptions& options)
    : options_(options) {
  options_.validate();
  for (const auto& p : points) {
    if (!p.allFinite()) throw std::invalid_argument("CatmullRomSpline: a point is not finite");
    if (p.cwiseAbs().maxCoeff() > kMaxCoordinateM)
      throw std::invalid_argument("CatmullRomSpline: a point is beyond 1e12 m of the origin (no place on Earth)");
    if (!points_.empty() && (p - points_.back()).norm() < options_.min_point_spacing_m) {
      ++dropped_;
      continue;
    }
    points_.push_back(p);
  }
  if (points_.size() < 2)
    throw std::invalid_argument("CatmullRomSpline: needs at least 2 distinct points, got " + std::to_string(points_.size()) +
                                " (of " + std::to_string(points.size()) + ")");
  const std::size_t n = points_.size();
  // Phantom end points reflected through the ends, so the end segments are defined.
  auto P = [&](std::ptrdiff_t k) -> Eigen::Vector2d {
    if (k < 0) return 2.0 * points_[0] - points_[1];
    if (k >= static_cast<std::ptrdiff_t>(n)) return 2.0 * points_[n - 1] - points_[n - 2];
    return points_[static_cast<std::size_t>(k)];
  };
  auto interval = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return std::pow((b - a).norm(), options_.alpha);  // knot spacing |b - a|^alpha (Barry-Goldman)
  };
  segments_.resize(n - 1);
  cumulative_.assign(n, 0.0);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const auto k = static_cast<std::ptrdiff_t>(i);
    const Eigen::Vector2d p0 = P(k - 1), p1 = P(k), p2 = P(k + 1), p3 = P(k + 2);
    const double d0 = interval(p0, p1), d1 = interval(p1, p2), d2 = interval(p2, p3);
    // Non-uniform Catmull-Rom tangents at p1 and p2 (derivatives in the knot parameter), scaled
    // by the segment's knot interval d1 for the local parameter tau in [0, 1].
    const Eigen::Vector2d m1 = ((p1 - p0) / d0 - (p2 - p0) / (d0 + d1) + (p2 - p1) / d1) * d1;
    const Eigen::Vector2d m2 = ((p2 - p1) / d1 - (p3 - p1) / (d1 + d2) + (p3 - p2) / d2) * d1;
    auto& s = segments_[i];
    s.c[0] = p1;
    s.c[1] = m1;
    s.c[2] = 3.0 * (p2 - p1) - 2.0 * m1 - m2;
    s.c[3] = 2.0 * (p1 - p2) + m1 + m2;
    s.length_m = segmentArcLength(i, 0.0, 1.0);
    cumulative_[i + 1] = cumulative_[i] + s.length_m;
  }
}

Eigen::Vector2d CatmullRomSpline::segmentPosition(std::size_t i, double tau) const {
  const auto& c = segments_[i].c;
  return c[0] + tau * (c[1] + tau * (c[2] + tau * c[3]));
}

Eigen::Vector2d CatmullRomSpline::segmentDerivative(std::size_t i, double tau) const {
  const auto& c = segments_[i].c;
  return c[1] + tau * (2.0 * c[2] + tau * 3.0 * c[3]);
}

double CatmullRomSpline::segmentArcLength(std::size_t i, double tau0, double tau1) const {
  // Adaptive Gauss-Legendre on the speed |p'(tau)|: split until the two halves agree with the
  // whole to the tolerance. The speed is smooth (sqrt of a quartic) away from cusps, so this
  // converges fast; the tolerance is relative to the integral (never below round-off) and the
  // number of panels is capped, so the work is bounded whatever the coordinates.
  auto gl = [&](double a, double b) {
    const double h = 0.5 * (b - a), m = 0.5 * (a + b);
    double sum = 0.0;
    for (std::size_t k = 0; k < kGlNodes.size(); ++k) sum += kGlWeights[k] * segmentDerivative(i, m + h * kGlNodes[k]).norm();
    return sum * h;
  };
  std::size_t panels = 1;
  auto adapt = [&](auto&& self, double a, double b, double whole, double tol, int depth) -> double {
    const double m = 0.5 * (a + b);
    const double left = gl(a, m), right = gl(m, b);
    panels += 1;
    if (depth >= kMaxDepth || panels >= options_.max_quadrature_panels || std::abs(left + right - whole) <= tol)
      return left + right;
    return self(self, a, m, left, 0.5 * tol, depth + 1) + self(self, m, b, right, 0.5 * tol, depth + 1);
  };
  if (!(tau1 > tau0)) return 0.0;
  const double whole = gl(tau0, tau1);
  const double rel = std::max(options_.quadrature_relative_tolerance, kToleranceFloor);
  // The reference magnitude for the tolerance: the integral itself, or the chord when the
  // estimate is degenerate (a cusp can make the 5-point estimate far too small).
  const double scale = std::max(whole, (segmentPosition(i, tau1) - segmentPosition(i, tau0)).norm());
  if (!(scale > 0.0)) return 0.0;
  return adapt(adapt, tau0, tau1, whole, rel * scale, 0);
}

namespace {
std::pair<std::size_t, double> locate(double t, std::size_t m) {
  t = std::clamp(t, 0.0, 1.0);
  const double x = t * static_cast<double>(m);
  const auto i = std::min(static_cast<std::size_t>(x), m - 1);
  return {i, x - static_cast<double>(i)};
}
}  // namespace

Eigen::Vector2d CatmullRomSpline::position(double t) const {
  const auto [i, tau] = locate(t, segments_.size());
  return segmentPosition(i, tau);
}

Eigen::Vector2d CatmullRomSpline::derivative(double t) const {
  const auto [i, tau] = locate(t, segments_.size());
  return segmentDerivative(i, tau) * static_cast<double>(segments_.size());
}

double CatmullRomSpline::arcLength(double t) const {
  const auto [i, tau] = locate(t, segments_.size());
  return cumulative_[i] + segmentArcLength(i, 0.0, tau);
}

double CatmullRomSpline::parameterAtArcLength(double s_m) const {
  const std::size_t m = segments_.size();
  const double s = std::clamp(s_m, 0.0, length());
  // Segment i with cumulative_[i] <= s < cumulative_[i + 1] (the last one for s = length()).
  auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  std::size_t i = it == cumulative_.begin() ? 0 : static_cast<std::size_t>(it - cumulative_.begin()) - 1;
  i = std::min(i, m - 1);
  const double target = s - cumulative_[i];
  const double seg_len = segments_[i].length_m;
  if (seg_len <= 0.0) return static_cast<double>(i) / static_cast<double>(m);
  // Newton on f(tau) = s_i(tau) - target with f'(tau) = |p'(tau)|, safeguarded by bisection on
  // the bracket [lo, hi] (f is increasing), so it cannot leave the segment or stall.
  double lo = 0.0, hi = 1.0, tau = std::clamp(target / seg_len, 0.0, 1.0);
  const double tol = 10.0 * std::max(options_.quadrature_relative_tolerance, kToleranceFloor) * seg_len;
  for (int iter = 0; iter < 100; ++iter) {
    const double f = segmentArcLength(i, 0.0, tau) - target;
    if (std::abs(f) <= tol) break;
    if (f > 0.0) hi = tau; else lo = tau;
    const double speed = segmentDerivative(i, tau).norm();
    double next = speed > 0.0 ? tau - f / speed : -1.0;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (hi - lo < 1e-15) break;
    tau = next;
  }
  return (static_cast<double>(i) + tau) / static_cast<double>(m);
}

Eigen::Vector2d CatmullRomSpline::positionAtFraction(double u) const {
  return position(parameterAtArcLength(std::clamp(u, 0.0, 1.0) * length()));
}

}  // namespace tamar::eval
