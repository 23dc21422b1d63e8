#include "tamar/estimator/percentile.hpp"

#include <algorithm>
#include <cmath>

namespace tamar {

double quantileOfSorted(const std::vector<double>& sorted, double q) {
  const double h = (static_cast<double>(sorted.size()) - 1.0) * std::clamp(q, 0.0, 1.0);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  if (lo + 1 >= sorted.size()) return sorted.back();
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[lo + 1] - sorted[lo]);
}

double percentile(std::vector<double> values, double q, double if_empty) {
  if (values.empty()) return if_empty;
  std::sort(values.begin(), values.end());
  return quantileOfSorted(values, q);
}

double lowerPercentile(std::vector<double> values, double q, double if_empty) {
  if (values.empty()) return if_empty;
  const auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<long>(k), values.end());
  return values[k];
}

}  // namespace tamar
