// Error statistics and the chi-square / Rayleigh fits of the error distribution.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tamar/eval/statistics.hpp"

namespace tamar::eval {
namespace {

TEST(EvalStatistics, KnownValues) {
  const auto s = computeErrorStats({4.0, 1.0, 3.0, 2.0});
  EXPECT_EQ(s.n, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_NEAR(s.p90, 3.7, 1e-12);  // numpy.percentile([1,2,3,4], 90)
  EXPECT_NEAR(s.std_dev, std::sqrt(1.25), 1e-12);
  EXPECT_THROW(computeErrorStats({}), std::invalid_argument);
  EXPECT_THROW(computeErrorStats({1.0, NAN}), std::invalid_argument);
  const auto h = makeHistogram({0.5, 1.5, 1.6, 2.0}, 2);
  EXPECT_EQ(h.counts, (std::vector<std::size_t>{1, 3}));
}

TEST(EvalStatistics, ChiSquareCdfMatchesClosedForm) {
  // 2 degrees of freedom: F(x) = 1 - exp(-x / 2c).
  for (double x : {0.1, 1.0, 3.0, 10.0}) EXPECT_NEAR(scaledChiSquareCdf(x, 2.0, 1.5), 1.0 - std::exp(-x / 3.0), 1e-12);
  EXPECT_NEAR(scaledChiSquarePdf(2.0, 2.0, 1.0), 0.5 * std::exp(-1.0), 1e-12);
}

TEST(EvalStatistics, FitRecoversSeededChiSquareAndRayleigh) {
  std::mt19937_64 rng(77);
  std::chi_squared_distribution<double> chi(3.0);
  std::vector<double> gamma_like;
  for (int k = 0; k < 20000; ++k) gamma_like.push_back(0.5 * chi(rng));
  const auto f = fitChiSquare(gamma_like);
  ASSERT_TRUE(f.valid) << f.reason;
  EXPECT_NEAR(f.dof, 3.0, 0.1);
  EXPECT_NEAR(f.scale, 0.5, 0.02);
  EXPECT_LT(f.ks_distance, 0.015);

  // |2D isotropic Gaussian|, sigma 2 m: the Rayleigh fit finds sigma, and its shape fits.
  std::normal_distribution<double> nd(0.0, 2.0);
  std::vector<double> radial;
  for (int k = 0; k < 20000; ++k) radial.push_back(std::hypot(nd(rng), nd(rng)));
  const auto r = fitChiSquare(radial);
  EXPECT_NEAR(r.rayleigh_sigma, 2.0, 0.03);
  EXPECT_LT(r.rayleigh_ks_distance, 0.015);
  // ... and data that are not Rayleigh (uniform) are told apart by the KS distance.
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  std::vector<double> uni;
  for (int k = 0; k < 20000; ++k) uni.push_back(ud(rng));
  EXPECT_GT(fitChiSquare(uni).rayleigh_ks_distance, 0.05);

  EXPECT_FALSE(fitChiSquare({1.0, 2.0}).valid);
  std::vector<double> with_zero(20, 1.0);
  with_zero[3] = 0.0;
  const auto z = fitChiSquare(with_zero);
  EXPECT_FALSE(z.valid);
  EXPECT_FALSE(z.reason.empty());
}

}  // namespace
}  // namespace tamar::eval
