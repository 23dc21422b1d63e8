// Summary statistics of position errors, histograms, and the chi-square fit of the error
// distribution the paper alludes to (sec. IV-B: "very reminiscent of the chi^2 distribution").
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace tamar::eval {

/// Statistics of a set of non-negative errors (m, or whatever unit the caller's name says).
struct ErrorStats {
  std::size_t n = 0;
  double rmse = 0.0;    ///< sqrt(mean(e^2))
  double mean = 0.0;
  double median = 0.0;
  double std_dev = 0.0;  ///< population standard deviation
  double min = 0.0;
  double max = 0.0;
  double p90 = 0.0;      ///< percentiles, linear interpolation between order statistics
  double p95 = 0.0;
  double p99 = 0.0;
};

/// Throws std::invalid_argument when `errors` is empty or holds a NaN/inf.
ErrorStats computeErrorStats(const std::vector<double>& errors);

/// The q-quantile (q in [0, 1]) of sorted values, linear interpolation (numpy's default).
double quantileSorted(const std::vector<double>& sorted, double q);

struct Histogram {
  std::vector<double> edges;          ///< bins + 1 edges, from 0 (or min) to max
  std::vector<std::size_t> counts;    ///< one per bin
};
/// `bins` equal bins over [0, max(values)]; throws std::invalid_argument when empty or bins == 0.
Histogram makeHistogram(const std::vector<double>& values, std::size_t bins);

/// Two fits of the error distribution, both by maximum likelihood:
/// - scaled chi-square: e / c ~ chi^2(k), i.e. a Gamma(k/2, 2c) law — the paper's reading;
/// - Rayleigh: e = |n| with n ~ N(0, sigma^2 I_2), i.e. (e / sigma)^2 ~ chi^2(2) — what an
///   isotropic 2D Gaussian position error gives.
/// Each comes with its Kolmogorov-Smirnov distance D = sup |F_empirical - F_fit|. Samples taken
/// along one trajectory are strongly correlated, so D is a shape measure, not a test with a p-value.
struct ChiSquareFit {
  bool valid = false;
  std::string reason;            ///< why not valid (too few samples, zero errors, ...)
  double dof = 0.0;              ///< k
  double scale = 0.0;            ///< c
  double ks_distance = 0.0;      ///< D of the scaled chi-square fit
  double rayleigh_sigma = 0.0;   ///< sigma of the Rayleigh fit
  double rayleigh_ks_distance = 0.0;
};
ChiSquareFit fitChiSquare(const std::vector<double>& errors);

/// Density and distribution function of c * chi^2(k) at x >= 0.
double scaledChiSquarePdf(double x, double dof, double scale);
double scaledChiSquareCdf(double x, double dof, double scale);

}  // namespace tamar::eval
