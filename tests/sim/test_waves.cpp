// Wave field: variance matches the spectrum (Hs to a few %), phase speed matches dispersion,
// pure function of (x, y, t, seed), flat water when Hs = 0, and the Gerstner inversion is right.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tamar/sim/wave_field.hpp"

namespace tamar::sim {
namespace {

constexpr double kG = 9.80665;

TEST(WaveField, VarianceOfSimulatedHeightGivesTheSignificantHeight) {
  for (auto spectrum : {WaveSpectrum::kJonswap, WaveSpectrum::kPiersonMoskowitz}) {
    WaveOptions o;
    o.spectrum = spectrum;
    o.significant_height_m = 0.5;
    o.peak_period_s = 3.0;
    o.components = 128;
    const WaveField w(o, 7);
    EXPECT_NEAR(4.0 * std::sqrt(w.heightVariance()), 0.5, 1e-12);
    // Sample variance over time at scattered points (particle elevation: the linear sea).
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int p = 0; p < 4; ++p)
      for (double t = 0; t < 1200.0; t += 0.25) {
        const double h = w.sample(37.0 * p, -11.0 * p, t).height_m;
        sum += h;
        sum2 += h * h;
        ++n;
      }
    const double var = sum2 / n - (sum / n) * (sum / n);
    EXPECT_NEAR(4.0 * std::sqrt(var), 0.5, 0.5 * 0.04) << "spectrum " << static_cast<int>(spectrum);
    EXPECT_NEAR(sum / n, 0.0, 0.01);
  }
}

TEST(WaveField, SpectralDensityIntegratesToTheVariance) {
  WaveOptions o;
  o.significant_height_m = 0.8;
  const double wp = 2 * std::numbers::pi / o.peak_period_s;
  double m0 = 0;
  const double dw = 1e-2;
  for (double w = 0.5 * wp; w < 4.0 * wp; w += dw) m0 += waveSpectralDensity(o, w + dw / 2) * dw;
  EXPECT_NEAR(4.0 * std::sqrt(m0), 0.8, 0.8 * 0.005);
  // The peak is where it should be.
  double best = 0, best_w = 0;
  for (double w = 0.5 * wp; w < 4.0 * wp; w += dw)
    if (waveSpectralDensity(o, w) > best) best = waveSpectralDensity(o, w), best_w = w;
  EXPECT_NEAR(best_w, wp, 0.01 * wp);
}

TEST(WaveField, PhaseSpeedMatchesDeepWaterDispersion) {
  WaveOptions o;
  o.significant_height_m = 0.2;
  o.peak_period_s = 4.0;
  o.components = 1;
  o.spreading_exponent = 100.0;
  o.direction_deg = 90.0;  // travelling east
  o.steepness = 0.0;
  const WaveField w(o, 3);
  const WaveComponent& c = w.components().front();
  EXPECT_NEAR(c.omega_radps * c.omega_radps, kG * c.wavenumber_radpm, 1e-9);
  // Measure it: track a crest along the direction of travel over 1 s.
  const double ux = std::cos(c.direction_rad), uy = std::sin(c.direction_rad);
  auto crest = [&](double t, double s0) {
    double best = -1e9, best_s = 0;
    for (double s = s0; s < s0 + 2 * std::numbers::pi / c.wavenumber_radpm; s += 0.001) {
      const double h = w.sample(s * ux, s * uy, t).height_m;
      if (h > best) best = h, best_s = s;
    }
    return best_s;
  };
  const double s0 = crest(0.0, 0.0);
  const double s1 = crest(1.0, s0 + 0.05);
  const double c_measured = (s1 - s0) / 1.0;
  const double c_theory = kG / c.omega_radps;  // deep water: c = g / omega
  EXPECT_NEAR(c_measured, c_theory, 0.002 * c_theory + 0.002);
}

TEST(WaveField, FiniteDepthDispersionSolvesTheRelation) {
  for (double depth : {0.5, 2.0, 5.0, 50.0}) {
    for (double omega : {0.5, 1.5, 4.0}) {
      const double k = dispersionWavenumber(omega, depth);
      EXPECT_NEAR(kG * k * std::tanh(k * depth), omega * omega, 1e-9 * omega * omega);
    }
  }
}

TEST(WaveField, IsAPureFunctionOfPositionTimeAndSeed) {
  WaveOptions o;
  const WaveField a(o, 42), b(o, 42), c(o, 43);
  EXPECT_EQ(a.sample(3.5, -2.0, 12.25).height_m, b.sample(3.5, -2.0, 12.25).height_m);
  EXPECT_EQ(a.height(3.5, -2.0, 12.25), b.height(3.5, -2.0, 12.25));
  EXPECT_NE(a.sample(3.5, -2.0, 12.25).height_m, c.sample(3.5, -2.0, 12.25).height_m);
  // Query order does not matter.
  const double h1 = a.height(1, 1, 1);
  (void)a.height(100, 5, 50);
  EXPECT_EQ(a.height(1, 1, 1), h1);
}

TEST(WaveField, FlatWaterWhenSignificantHeightIsZero) {
  WaveOptions o;
  o.significant_height_m = 0.0;
  const WaveField w(o, 1);
  EXPECT_TRUE(w.components().empty());
  const WaveSample s = w.sample(10, 20, 30);
  EXPECT_EQ(s.height_m, 0.0);
  EXPECT_EQ(s.velocity_mps.norm(), 0.0);
}

TEST(WaveField, HeightAtWorldPointInvertsTheGerstnerDisplacement) {
  WaveOptions o;
  o.significant_height_m = 0.6;
  o.steepness = 0.8;
  const WaveField w(o, 5);
  ASSERT_GT(w.effectiveSteepness(), 0.0);
  for (double x = -20; x < 20; x += 3.7) {
    // The particle at rest position x sits at x + D; the world-point height there is its height.
    const WaveSample p = w.sample(x, 2.0, 7.0);
    const double h = w.height(x + p.displacement_m.x(), 2.0 + p.displacement_m.y(), 7.0);
    EXPECT_NEAR(h, p.height_m, 1e-4);
  }
}

TEST(WaveOptions, RejectsOutOfRangeValuesNamingTheField) {
  WaveOptions o;
  o.peak_period_s = 0.1;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("peak_period_s"), std::string::npos);
  }
}

}  // namespace
}  // namespace tamar::sim

#include "tamar/sim/clock.hpp"

namespace tamar::sim {
namespace {

TEST(PeriodicSchedule, OffsetRateAndJitterAreHonouredAndOrdered) {
  PeriodicSchedule exact(SensorTiming{250.0, 0.01, 0.0}, 1);
  EXPECT_EQ(exact.next(), secondsToNs(0.01));
  for (int k = 0; k < 1000; ++k) exact.advance();
  EXPECT_EQ(exact.next(), secondsToNs(0.01) + 4'000'000'000LL);  // no drift from rounding
  PeriodicSchedule jittery(SensorTiming{20.0, 0.0, 0.001}, 2);
  TimeNs last = -1;
  double ss = 0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    EXPECT_GT(jittery.next(), last);
    last = jittery.next();
    const double err = nsToSeconds(jittery.next() - secondsToNs(k / 20.0));
    ss += err * err;
    jittery.advance();
  }
  EXPECT_NEAR(std::sqrt(ss / n), 0.001, 0.0001);
  EXPECT_THROW(SensorTiming({20.0, 0.0, 0.01}).validate("camera"), std::invalid_argument);
}

TEST(PeriodicSchedule, StreamSeedsAreDistinctAndStable) {
  EXPECT_NE(streamSeed(1, 1), streamSeed(1, 2));
  EXPECT_NE(streamSeed(1, 1), streamSeed(2, 1));
  EXPECT_EQ(streamSeed(5, 3), streamSeed(5, 3));
}

}  // namespace
}  // namespace tamar::sim
