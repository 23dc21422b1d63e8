#include "tamar/eval/statistics.hpp"

#include "tamar/estimator/percentile.hpp"

#include <unsupported/Eigen/SpecialFunctions>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace tamar::eval {

double quantileSorted(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) throw std::invalid_argument("quantileSorted: no values");
  return quantileOfSorted(sorted, q);
}

ErrorStats computeErrorStats(const std::vector<double>& errors) {
  if (errors.empty()) throw std::invalid_argument("computeErrorStats: no errors");
  for (double e : errors)
    if (!std::isfinite(e)) throw std::invalid_argument("computeErrorStats: an error is not finite");
  std::vector<double> s = errors;
  std::sort(s.begin(), s.end());
  ErrorStats st;
  st.n = s.size();
  const double n = static_cast<double>(s.size());
  double sum = 0.0, sum_sq = 0.0;
  for (double e : s) {
    sum += e;
    sum_sq += e * e;
  }
  st.mean = sum / n;
  st.rmse = std::sqrt(sum_sq / n);
  double var = 0.0;
  for (double e : s) var += (e - st.mean) * (e - st.mean);
  st.std_dev = std::sqrt(var / n);
  st.min = s.front();
  st.max = s.back();
  st.median = quantileSorted(s, 0.5);
  st.p90 = quantileSorted(s, 0.90);
  st.p95 = quantileSorted(s, 0.95);
  st.p99 = quantileSorted(s, 0.99);
  return st;
}

Histogram makeHistogram(const std::vector<double>& values, std::size_t bins) {
  if (values.empty()) throw std::invalid_argument("makeHistogram: no values");
  if (bins == 0) throw std::invalid_argument("makeHistogram: bins must be > 0");
  const double lo = std::min(0.0, *std::min_element(values.begin(), values.end()));
  double hi = *std::max_element(values.begin(), values.end());
  if (!(hi > lo)) hi = lo + 1.0;
  Histogram h;
  h.counts.assign(bins, 0);
  for (std::size_t k = 0; k <= bins; ++k) h.edges.push_back(lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(bins));
  for (double v : values) {
    auto b = static_cast<std::size_t>((v - lo) / (hi - lo) * static_cast<double>(bins));
    ++h.counts[std::min(b, bins - 1)];
  }
  return h;
}

double scaledChiSquarePdf(double x, double dof, double scale) {
  if (x < 0.0 || dof <= 0.0 || scale <= 0.0) return 0.0;
  if (x == 0.0) return dof < 2.0 ? INFINITY : (dof == 2.0 ? 1.0 / (2.0 * scale) : 0.0);
  // c chi^2(k) = Gamma(shape k/2, scale 2c): f(x) = x^{a-1} e^{-x/th} / (Gamma(a) th^a).
  const double a = 0.5 * dof, th = 2.0 * scale;
  return std::exp((a - 1.0) * std::log(x) - x / th - std::lgamma(a) - a * std::log(th));
}

double scaledChiSquareCdf(double x, double dof, double scale) {
  if (x <= 0.0) return 0.0;
  return Eigen::numext::igamma(0.5 * dof, x / (2.0 * scale));  // regularised lower incomplete gamma P(a, x)
}

namespace {
template <typename Cdf>
double ksDistance(const std::vector<double>& sorted, Cdf cdf) {
  const double n = static_cast<double>(sorted.size());
  double d = 0.0;
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    const double f = cdf(sorted[i]);
    d = std::max({d, static_cast<double>(i + 1) / n - f, f - static_cast<double>(i) / n});
  }
  return d;
}
}  // namespace

ChiSquareFit fitChiSquare(const std::vector<double>& errors) {
  ChiSquareFit fit;
  if (errors.size() < 10) {
    fit.reason = "fewer than 10 errors";
    return fit;
  }
  std::vector<double> s = errors;
  std::sort(s.begin(), s.end());
  if (!std::isfinite(s.back()) || s.front() < 0.0) {
    fit.reason = "errors must be finite and >= 0";
    return fit;
  }
  const double n = static_cast<double>(s.size());
  double sum_sq = 0.0;
  for (double e : s) sum_sq += e * e;
  // Rayleigh MLE: sigma^2 = sum e^2 / (2 n).
  if (sum_sq > 0.0) {
    fit.rayleigh_sigma = std::sqrt(sum_sq / (2.0 * n));
    const double s2 = fit.rayleigh_sigma * fit.rayleigh_sigma;
    fit.rayleigh_ks_distance = ksDistance(s, [&](double x) { return 1.0 - std::exp(-x * x / (2.0 * s2)); });
  }
  if (s.front() <= 0.0) {
    fit.reason = "an error is exactly 0: the chi-square (Gamma) likelihood is degenerate";
    return fit;
  }
  // Gamma MLE (Minka 2002): s = ln mean - mean ln x; closed-form start, then Newton on
  // ln a - psi(a) = s.
  double mean = 0.0, mean_log = 0.0;
  for (double e : s) {
    mean += e;
    mean_log += std::log(e);
  }
  mean /= n;
  mean_log /= n;
  const double sl = std::log(mean) - mean_log;
  if (!(sl > 1e-12)) {
    fit.reason = "all errors are equal";
    return fit;
  }
  double a = (3.0 - sl + std::sqrt((sl - 3.0) * (sl - 3.0) + 24.0 * sl)) / (12.0 * sl);
  for (int it = 0; it < 50; ++it) {
    const double g = std::log(a) - Eigen::numext::digamma(a) - sl;
    const double dg = 1.0 / a - Eigen::numext::polygamma(1.0, a);
    const double next = a - g / dg;
    const double step = next - a;
    a = next > 0.0 ? next : 0.5 * a;
    if (std::abs(step) < 1e-12 * a) break;
  }
  fit.dof = 2.0 * a;
  fit.scale = mean / a / 2.0;
  fit.ks_distance = ksDistance(s, [&](double x) { return scaledChiSquareCdf(x, fit.dof, fit.scale); });
  fit.valid = std::isfinite(fit.dof) && std::isfinite(fit.scale);
  if (!fit.valid) fit.reason = "the fit did not converge";
  return fit;
}

}  // namespace tamar::eval
