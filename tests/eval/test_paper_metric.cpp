// The paper's evaluation (sec. IV-A, eq. 17-19): arc-length reparametrisation of Catmull-Rom
// splines and the least-squares 2D affine map, on synthetic curves with known answers and on a
// real GNSS track.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "tamar/eval/io.hpp"
#include "tamar/eval/paper_metric.hpp"
#include "tamar/test/data.hpp"

namespace tamar::eval {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// A boat-like meandering route, ~420 m, as a function of tau in [0, 1].
Eigen::Vector2d route(double tau) {
  return {300.0 * tau + 15.0 * std::sin(2.0 * kPi * tau),
          40.0 * std::sin(2.0 * kPi * 1.5 * tau) + 10.0 * std::sin(2.0 * kPi * 4.0 * tau)};
}

std::vector<Eigen::Vector2d> sampleUniform(std::size_t n) {
  std::vector<Eigen::Vector2d> out;
  for (std::size_t k = 0; k < n; ++k) out.push_back(route(static_cast<double>(k) / static_cast<double>(n - 1)));
  return out;
}

/// Non-uniform samples: a monotone warp of tau plus seeded jitter, both ends included.
std::vector<Eigen::Vector2d> sampleNonUniform(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  std::vector<double> taus;
  for (std::size_t k = 0; k < n; ++k) {
    double x = static_cast<double>(k);
    if (k > 0 && k + 1 < n) x += jitter(rng);
    const double s = x / static_cast<double>(n - 1);
    taus.push_back(s + 0.08 * std::sin(2.0 * kPi * s) / (2.0 * kPi) * 2.0);  // speed varies by +-16 %
  }
  std::vector<Eigen::Vector2d> out;
  for (double t : taus) out.push_back(route(t));
  return out;
}

struct Similarity2 {
  Eigen::Matrix2d sR;
  Eigen::Vector2d t;
};
Similarity2 randomSimilarity(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> angle(-kPi, kPi), scale(0.3, 3.0), shift(-1000.0, 1000.0);
  const double s = scale(rng);
  return {s * Eigen::Rotation2Dd(angle(rng)).toRotationMatrix(), Eigen::Vector2d(shift(rng), shift(rng))};
}

TEST(EvalCatmullRom, InterpolatesItsPointsAndStraightLineLengthIsExact) {
  std::vector<Eigen::Vector2d> pts;
  for (double x : {0.0, 1.0, 3.0, 3.5, 7.0, 10.0}) pts.emplace_back(2.0 * x, -x);  // collinear, uneven spacing
  for (double alpha : {0.0, 0.5, 1.0}) {
    CatmullRomOptions o;
    o.alpha = alpha;
    const CatmullRomSpline s(pts, o);
    for (std::size_t i = 0; i < pts.size(); ++i)
      EXPECT_LT((s.position(static_cast<double>(i) / 5.0) - pts[i]).norm(), 1e-12) << "alpha " << alpha << " point " << i;
    if (alpha == 1.0) {
      EXPECT_NEAR(s.length(), std::sqrt(5.0) * 10.0, 1e-9);  // chordal: no overshoot on a line
    }
  }
}

TEST(EvalCatmullRom, CircleLengthConverges) {
  // 400 points on a circle of radius 50 m: the spline's length is the circumference to 1e-5.
  std::vector<Eigen::Vector2d> pts;
  const int n = 400;
  for (int k = 0; k <= n; ++k) pts.emplace_back(50.0 * std::cos(2.0 * kPi * k / n), 50.0 * std::sin(2.0 * kPi * k / n));
  const CatmullRomSpline s(pts);
  EXPECT_NEAR(s.length(), 2.0 * kPi * 50.0, 2.0 * kPi * 50.0 * 1e-5);
}

TEST(EvalCatmullRom, ArcLengthSamplesAreEquallySpaced) {
  // Stated tolerance: consecutive samples at u = k/(n-1) are L/(n-1) apart along the curve to
  // within 1e-6 of L/(n-1), the along-curve distance measured independently of the spline's own
  // quadrature (a polyline of 400k points in the spline parameter).
  const auto pts = sampleNonUniform(120, 7);
  const CatmullRomSpline s(pts);
  const std::size_t dense = 400000;
  std::vector<double> cum(dense + 1, 0.0);
  Eigen::Vector2d prev = s.position(0.0);
  for (std::size_t k = 1; k <= dense; ++k) {
    const Eigen::Vector2d p = s.position(static_cast<double>(k) / dense);
    cum[k] = cum[k - 1] + (p - prev).norm();
    prev = p;
  }
  auto polylineLengthAt = [&](double t) {
    const double x = t * dense;
    const auto i = std::min(static_cast<std::size_t>(x), dense - 1);
    return cum[i] + (x - static_cast<double>(i)) * (cum[i + 1] - cum[i]);
  };
  EXPECT_NEAR(cum.back(), s.length(), 1e-6 * s.length());
  const std::size_t n = 301;
  const double step = s.length() / static_cast<double>(n - 1);
  double worst = 0.0, prev_s = 0.0;
  for (std::size_t k = 1; k < n; ++k) {
    const double u = static_cast<double>(k) / static_cast<double>(n - 1);
    const double t = s.parameterAtArcLength(u * s.length());
    EXPECT_NEAR(s.arcLength(t), u * s.length(), 1e-8);  // inversion accurate to 10 nm
    const double sk = polylineLengthAt(t);
    worst = std::max(worst, std::abs((sk - prev_s) - step));
    prev_s = sk;
  }
  EXPECT_LT(worst, 1e-6 * step) << "worst spacing error " << worst << " m of " << step << " m";
  // Linear interpolation of the chord length would not pass: the points are unevenly spaced.
}

TEST(EvalCatmullRom, RepeatedPointsAreDroppedAndCounted) {
  const std::vector<Eigen::Vector2d> pts = {{0, 0}, {0, 0}, {1, 0}, {1, 0}, {1, 0}, {2, 1}};
  const CatmullRomSpline s(pts);
  EXPECT_EQ(s.droppedPoints(), 3u);
  EXPECT_EQ(s.segmentCount(), 2u);
  EXPECT_THROW(CatmullRomSpline({{1, 1}, {1, 1}}), std::invalid_argument);
  CatmullRomOptions bad;
  bad.alpha = 2.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(EvalCatmullRom, FarOffFixIsIntegratedToRelativePrecisionWithBoundedWork) {
  // Hostile input: a UTM-like track (~5e6 m coordinates) with one "null island" fix at (0, 0),
  // so two segments are ~5000 km long. An absolute tolerance below their round-off could never
  // be met (2^30 splits); the relative one finishes and still gets the straight parts exact.
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k < 20; ++k) pts.emplace_back(430000.0 + 5.0 * k, 5.8e6 + 2.0 * k);
  pts.insert(pts.begin() + 10, Eigen::Vector2d(0.0, 0.0));
  CatmullRomOptions o;
  o.alpha = 1.0;
  const CatmullRomSpline s(pts, o);
  const double chord = pts[9].norm() + pts[11].norm();
  EXPECT_GT(s.length(), chord);  // the curve bends through the far point: longer than the chords
  EXPECT_LT(s.length(), 1.2 * chord);  // the chordal curve swings wide of the far point
  const double t = s.parameterAtArcLength(0.5 * s.length());
  EXPECT_NEAR(s.arcLength(t), 0.5 * s.length(), 1e-8 * s.length());
  // A far-away estimate through the whole paper metric: it finishes, and reports the far point.
  const auto r = evaluatePaperMetric(pts, pts, PaperMetricOptions{});
  EXPECT_LT(r.stats.max, 1e-6 * s.length());
  CatmullRomOptions bad;
  bad.quadrature_relative_tolerance = 0.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = {};
  bad.max_quadrature_panels = 1;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(EvalPaperMetric, FitAffineRecoversKnownMapAndRejectsCollinear) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> nd(0.0, 100.0);
  Eigen::Matrix<double, 2, 3> A;
  A << 1.3, -0.4, 512.0, 0.2, 0.7, -77.0;
  std::vector<Eigen::Vector2d> from, to;
  for (int k = 0; k < 50; ++k) {
    from.emplace_back(nd(rng) + 4.6e5, nd(rng) + 5.4e6);  // UTM-sized coordinates
    to.push_back(A.leftCols<2>() * from.back() + A.col(2));
  }
  const auto fit = fitAffine2d(from, to);
  EXPECT_LT((fit.leftCols<2>() - A.leftCols<2>()).cwiseAbs().maxCoeff(), 1e-9);
  for (std::size_t k = 0; k < from.size(); ++k) EXPECT_LT((fit.leftCols<2>() * from[k] + fit.col(2) - to[k]).norm(), 1e-6);
  const std::vector<Eigen::Vector2d> line = {{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  EXPECT_THROW(fitAffine2d(line, line), std::invalid_argument);
}

TEST(EvalPaperMetric, SimilarityWithNonUniformResamplingIsRecovered) {
  const auto ref = sampleUniform(350);  // ~1.2 m spacing, like 1 Hz GPS at 2.4 kn... denser is easier
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto sim = randomSimilarity(seed);
    auto est = sampleNonUniform(530, 100 + seed);
    for (auto& p : est) p = sim.sR * p + sim.t;
    const auto r = evaluatePaperMetric(ref, est, PaperMetricOptions{});
    EXPECT_EQ(r.n, 1000u);
    EXPECT_LT(r.stats.max, 0.02) << "seed " << seed << ": max " << r.stats.max << " m on a " << r.reference_length_m << " m route";
    EXPECT_LT(r.stats.rmse, 0.005) << "seed " << seed;
    // The map is the inverse similarity.
    const Eigen::Matrix2d M_expected = sim.sR.inverse();
    EXPECT_LT((r.A_ref_est.leftCols<2>() - M_expected).norm(), 1e-4 * M_expected.norm()) << "seed " << seed;
    EXPECT_NEAR(r.affine_anisotropy, 1.0, 1e-4);
    EXPECT_NEAR(r.affine_scale * sim.sR.col(0).norm(), 1.0, 1e-4);
    EXPECT_NEAR(r.reference_length_m, r.estimate_length_m / sim.sR.col(0).norm(), 1e-5 * r.reference_length_m);
  }
}

TEST(EvalPaperMetric, WithoutArcLengthTheSameCurvesDoNotMatch) {
  // Control: pairing the same two point sets by index fraction instead of arc length gives metres
  // of error, so the test above really exercises the reparametrisation.
  const auto ref = sampleUniform(350);
  const auto est = sampleNonUniform(530, 101);
  const CatmullRomSpline g(ref), v(est);
  std::vector<Eigen::Vector2d> gs, vs;
  for (int k = 0; k < 1000; ++k) {
    gs.push_back(g.position(k / 999.0));
    vs.push_back(v.position(k / 999.0));
  }
  const auto A = fitAffine2d(vs, gs);
  double worst = 0.0;
  for (int k = 0; k < 1000; ++k) worst = std::max(worst, (A.leftCols<2>() * vs[static_cast<std::size_t>(k)] + A.col(2) - gs[static_cast<std::size_t>(k)]).norm());
  EXPECT_GT(worst, 1.0);
}

TEST(EvalPaperMetric, GeneralAffineErrorIsSmallAndHonestlyReported) {
  const auto ref = sampleUniform(350);
  auto est = sampleNonUniform(530, 5);
  Eigen::Matrix2d M;
  M << 1.25, 0.3, -0.1, 0.8;  // anisotropic scale and shear: arc-length fractions change
  for (auto& p : est) p = M * p + Eigen::Vector2d(20.0, -5.0);
  const auto r = evaluatePaperMetric(ref, est, PaperMetricOptions{});
  // Not hidden: there is a residual, clearly above the similarity case ...
  EXPECT_GT(r.stats.max, 0.1);
  // ... but small against the route, and the map's departure from a similarity is reported.
  EXPECT_LT(r.stats.rmse, 0.02 * r.reference_length_m);
  const Eigen::JacobiSVD<Eigen::Matrix2d> svd(M);
  EXPECT_NEAR(r.affine_anisotropy, svd.singularValues()(0) / svd.singularValues()(1), 0.1);
  // The reported statistics are those of |A v - g| at the returned samples.
  double mx = 0.0, ss = 0.0;
  for (std::size_t k = 0; k < r.n; ++k) {
    const double e = (r.A_ref_est.leftCols<2>() * r.estimate_xy[k] + r.A_ref_est.col(2) - r.reference_xy_m[k]).norm();
    EXPECT_DOUBLE_EQ(e, r.error_m[k]);
    mx = std::max(mx, e);
    ss += e * e;
  }
  EXPECT_DOUBLE_EQ(r.stats.max, mx);
  EXPECT_NEAR(r.stats.rmse, std::sqrt(ss / static_cast<double>(r.n)), 1e-12);
}

TEST(EvalPaperMetric, SameInputsGiveBitIdenticalResults) {
  const auto ref = sampleUniform(200);
  const auto est = sampleNonUniform(300, 9);
  const auto a = evaluatePaperMetric(ref, est, PaperMetricOptions{});
  const auto b = evaluatePaperMetric(ref, est, PaperMetricOptions{});
  EXPECT_EQ(a.error_m, b.error_m);
  EXPECT_EQ(a.A_ref_est, b.A_ref_est);
}

/// The georeferenced GNSS track mapped by a similarity, plus seeded noise on x and y: white, or
/// first-order Gauss-Markov (time constant 30 s, like a GNSS error or a slowly drifting VO).
Trajectory noisyScaledCopy(const Trajectory& t, double noise_m, bool correlated, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  const Eigen::Matrix2d sR = 0.8 * Eigen::Rotation2Dd(0.5).toRotationMatrix();
  const double phi = std::exp(-1.4 / 30.0);  // the track has a fix every ~1.4 s
  Eigen::Vector2d gm = Eigen::Vector2d::Zero();
  Trajectory c = t;
  c.source = "noisy copy";
  for (auto& p : c.poses) {
    Eigen::Vector2d xy = sR * (p.p_body_in_world_m.head<2>() - Eigen::Vector2d(4.58e5, 5.429e6)) + Eigen::Vector2d(10, 20);
    const Eigen::Vector2d w(nd(rng), nd(rng));
    gm = correlated ? Eigen::Vector2d(phi * gm + noise_m * std::sqrt(1.0 - phi * phi) * w) : Eigen::Vector2d(noise_m * w);
    p.p_body_in_world_m.head<2>() = xy + gm;
  }
  return c;
}

TEST(EvalPaperMetric, GeoreferencedTrackAgainstNoisyScaledCopy) {
  TAMAR_REQUIRE_DATA(path, "trajectories/georeferenced.tum");
  const auto ref = readTum(path);
  ASSERT_GT(ref.poses.size(), 900u);
  const auto clean = evaluatePaperMetric(ref, noisyScaledCopy(ref, 0.0, false, 1), PaperMetricOptions{});
  EXPECT_GT(clean.reference_length_m, 1000.0);
  EXPECT_LT(clean.stats.max, 1e-6) << "same samples, same fractions: exact up to rounding";
  EXPECT_NEAR(clean.affine_scale, 1.0 / 0.8, 1e-9);

  double previous_rmse = clean.stats.rmse;
  for (double noise : {0.02, 0.05, 0.1}) {
    const auto r = evaluatePaperMetric(ref, noisyScaledCopy(ref, noise, true, 42), PaperMetricOptions{});
    // Scale absorbed by the affine map, which stays a similarity.
    EXPECT_NEAR(r.affine_scale * 0.8, 1.0, 1e-3) << "noise " << noise;
    EXPECT_LT(r.affine_anisotropy, 1.01) << "noise " << noise;
    // Small error, growing with the noise. It is several times the noise itself: the track has
    // standstills (5 % of its steps are under 0.15 m), where noise adds arc length to one curve
    // only and shifts the arc-length correspondence (docs/evaluation.md).
    EXPECT_LT(r.stats.median, 10.0 * noise) << "noise " << noise;
    EXPECT_LT(r.stats.max, 25.0 * noise) << "noise " << noise;
    EXPECT_GT(r.stats.rmse, previous_rmse) << "noise " << noise;
    previous_rmse = r.stats.rmse;
  }
}

TEST(EvalPaperMetric, DecimationTamesWhiteNoiseAtStandstills) {
  TAMAR_REQUIRE_DATA(path, "trajectories/georeferenced.tum");
  const auto ref = readTum(path);
  const auto noisy = noisyScaledCopy(ref, 0.5, false, 42);
  const auto raw = evaluatePaperMetric(ref, noisy, PaperMetricOptions{});
  PaperMetricOptions o;
  o.spline.min_point_spacing_m = 5.0;
  const auto decimated = evaluatePaperMetric(ref, noisy, o);
  EXPECT_GT(raw.estimate_length_m / 0.8, 1.2 * raw.reference_length_m) << "white noise inflates the arc length";
  EXPECT_LT(decimated.stats.median, 0.5 * raw.stats.median);
  EXPECT_GT(decimated.reference_points_dropped + decimated.estimate_points_dropped, 500u);
}

}  // namespace
}  // namespace tamar::eval
