// The one percentile of the code base (the estimator, the evaluation and the tools use it).
// Two rules, named for what they are:
//  - linear: linear interpolation between the order statistics (numpy's default), for figures;
//  - lower:  the order statistic at floor(q (n - 1)), no interpolation: what the estimator's
//            parallax tests use (a value some feature really has).
#pragma once

#include <vector>

namespace tamar {

/// The q-quantile (q clamped to [0, 1]) of sorted, non-empty values, linear interpolation.
double quantileOfSorted(const std::vector<double>& sorted, double q);

/// The q-quantile of `values` (any order), linear interpolation; `if_empty` when there are none.
double percentile(std::vector<double> values, double q, double if_empty);

/// The order statistic at floor(q (n - 1)) of `values` (any order); `if_empty` when there are none.
double lowerPercentile(std::vector<double> values, double q, double if_empty);

}  // namespace tamar
