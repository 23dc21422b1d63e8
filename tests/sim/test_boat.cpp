// The boat on Bullet: flat water gives a steady level boat; waves give roll and pitch whose
// spectra peak near the encounter frequency, with small-boat amplitudes; the LOS controller
// follows the route within a stated cross-track error at 5-7 knots.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <iostream>
#include <numbers>

#include "tamar/sim/boat.hpp"

namespace tamar::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRadToDeg = 180.0 / kPi;

RouteOptions straightEast(double length_m, double speed_kn = 6.0) {
  RouteOptions r;
  r.waypoints_enu_m = {Eigen::Vector2d(0, 0), Eigen::Vector2d(length_m, 0)};
  r.speed_kn = speed_kn;
  return r;
}

struct Series {
  std::vector<double> t, roll, pitch, yaw, z, speed, xtrack;
};

Series run(const WaveField& waves, const RouteOptions& route, double seconds, double record_from_s,
           BoatOptions boat = {}, double sample_hz = 50.0) {
  Boat b(boat, route, waves, 0.002, 99);
  Series s;
  const int steps = static_cast<int>(seconds / 0.002);
  const int every = static_cast<int>(1.0 / (sample_hz * 0.002));
  for (int i = 1; i <= steps; ++i) {
    b.step();
    const double t = nsToSeconds(b.state().t_ns);
    if (t < record_from_s || i % every != 0) continue;
    const Eigen::Vector3d rpy = b.state().rollPitchYaw();
    s.t.push_back(t);
    s.roll.push_back(rpy.x());
    s.pitch.push_back(rpy.y());
    s.yaw.push_back(rpy.z());
    s.z.push_back(b.state().T_world_body.translation().z());
    s.speed.push_back(b.state().v_body_in_world_mps.head<2>().norm());
    s.xtrack.push_back(b.state().cross_track_m);
  }
  return s;
}

double maxAbs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::fabs(x));
  return m;
}
double mean(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x;
  return m / static_cast<double>(v.size());
}
double stddev(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size()));
}

// Frequency (rad/s) of the largest periodogram peak of a detrended series sampled at fs,
// searched over [w_lo, w_hi] (direct DFT on a fine grid; smoothed over neighbouring bins).
double peakFrequency(const std::vector<double>& x, double fs, double w_lo, double w_hi) {
  const double m = mean(x);
  double best = -1, best_w = 0;
  std::vector<double> power;
  std::vector<double> ws;
  for (double w = w_lo; w <= w_hi; w += 0.02) {
    std::complex<double> acc = 0;
    for (std::size_t i = 0; i < x.size(); ++i) acc += (x[i] - m) * std::polar(1.0, -w * static_cast<double>(i) / fs);
    power.push_back(std::norm(acc));
    ws.push_back(w);
  }
  for (std::size_t i = 0; i < power.size(); ++i) {
    double p = 0;
    int n = 0;
    for (std::size_t j = (i >= 10 ? i - 10 : 0); j < std::min(power.size(), i + 11); ++j, ++n) p += power[j];
    if (p / n > best) best = p / n, best_w = ws[i];
  }
  return best_w;
}

TEST(Boat, FlatWaterGivesASteadyLevelBoat) {
  WaveOptions o;
  o.significant_height_m = 0.0;
  const WaveField flat(o, 1);
  const Series s = run(flat, straightEast(200), 20.0, 5.0);
  const double roll = maxAbs(s.roll) * kRadToDeg, pitch = maxAbs(s.pitch) * kRadToDeg;
  std::cout << "flat water: max |roll| " << roll << " deg, max |pitch| " << pitch << " deg, heave range "
            << maxAbs(s.z) << " m, speed " << mean(s.speed) << " m/s\n";
  EXPECT_LT(roll, 0.3);
  EXPECT_LT(pitch, 0.5);
  EXPECT_LT(stddev(s.pitch) * kRadToDeg, 0.05);
  EXPECT_LT(maxAbs(s.z), 0.02);  // floats at its design draft
  EXPECT_NEAR(mean(s.speed), 6.0 * 1852 / 3600, 0.1);
}

// Regular oblique head seas: roll and pitch must respond at the encounter frequency
// w_e = w - k U cos(beta), clearly apart from the wave's own frequency.
TEST(Boat, RollAndPitchSpectraPeakAtTheEncounterFrequency) {
  WaveOptions o;
  o.spectrum = WaveSpectrum::kRegular;
  o.significant_height_m = 0.3;
  o.peak_period_s = 4.0;
  o.depth_m = 100.0;
  o.direction_deg = 225.0;  // towards south-west; the boat heads east: oblique head seas (beta 135 deg)
  const WaveField waves(o, 4);
  const double U = 6.0 * 1852 / 3600;
  const Series s = run(waves, straightEast(300, 6.0), 40.0, 5.0, BoatOptions{}, 20.0);
  const double wp = 2 * kPi / o.peak_period_s;
  const double kp = dispersionWavenumber(wp, o.depth_m);
  const double we = wp - kp * U * std::cos(135.0 * kPi / 180.0);
  const double roll_peak = peakFrequency(s.roll, 20.0, 0.3, 6.0);
  const double pitch_peak = peakFrequency(s.pitch, 20.0, 0.3, 6.0);
  std::cout << "regular waves H 0.3 m (Hs-equivalent), T 4 s, oblique head seas: encounter " << we
            << " rad/s (wave " << wp << "); roll peak " << roll_peak << ", pitch peak " << pitch_peak << "\n";
  EXPECT_NEAR(roll_peak, we, 0.05 * we);
  EXPECT_NEAR(pitch_peak, we, 0.05 * we);
  EXPECT_GT(std::fabs(we - wp), 0.2 * wp);
}

// A JONSWAP estuary chop: roll and pitch in the range a small boat shows (stated: significant
// amplitude 2 sigma between 0.3 and 6 deg for Hs 0.3 m, Tp 3 s).
TEST(Boat, RollAndPitchAmplitudesInAnEstuaryChop) {
  WaveOptions o;
  o.significant_height_m = 0.3;
  o.peak_period_s = 3.0;
  o.components = 32;
  o.direction_deg = 225.0;
  const WaveField waves(o, 4);
  const Series s = run(waves, straightEast(300, 6.0), 30.0, 5.0, BoatOptions{}, 20.0);
  const double roll_amp = 2.0 * stddev(s.roll) * kRadToDeg, pitch_amp = 2.0 * stddev(s.pitch) * kRadToDeg;
  std::cout << "JONSWAP Hs 0.3 m Tp 3 s: significant roll amplitude " << roll_amp << " deg, pitch " << pitch_amp
            << " deg; max roll " << maxAbs(s.roll) * kRadToDeg << " deg, max pitch " << maxAbs(s.pitch) * kRadToDeg
            << " deg; heave std " << stddev(s.z) << " m\n";
  EXPECT_GT(roll_amp, 0.3);
  EXPECT_LT(roll_amp, 6.0);
  EXPECT_GT(pitch_amp, 0.3);
  EXPECT_LT(pitch_amp, 6.0);
}

// Stated: cross-track error at most 3 m anywhere (corners of ~25 deg included), RMS under 1 m.
TEST(Boat, FollowsABentRouteWithinThreeMetresAt5And7Knots) {
  WaveOptions o;
  o.significant_height_m = 0.15;
  o.peak_period_s = 2.5;
  o.components = 32;
  const WaveField waves(o, 8);
  for (double kn : {5.0, 7.0}) {
    RouteOptions r;
    r.speed_kn = kn;
    r.waypoints_enu_m = {Eigen::Vector2d(0, 0), Eigen::Vector2d(60, -28), Eigen::Vector2d(140, -40)};
    const double U = kn * 1852 / 3600;
    const Series s = run(waves, r, r.lengthM() / U - 2.0, 2.0, BoatOptions{}, 10.0);
    double ss = 0;
    for (double e : s.xtrack) ss += e * e;
    const double rms = std::sqrt(ss / static_cast<double>(s.xtrack.size()));
    const double xt = maxAbs(s.xtrack);
    std::cout << kn << " kn: max cross-track " << xt << " m, RMS " << rms << " m, mean speed " << mean(s.speed)
              << " m/s\n";
    EXPECT_LT(xt, 3.0);
    EXPECT_LT(rms, 1.0);
    EXPECT_NEAR(mean(s.speed), U, 0.1 * U);
  }
}

TEST(Boat, HeadingOscillatesALittleOnAStraightLeg) {
  WaveOptions o;
  o.significant_height_m = 0.0;
  const WaveField flat(o, 1);
  const Series s = run(flat, straightEast(300), 40.0, 10.0, BoatOptions{}, 20.0);
  const double osc = stddev(s.yaw) * kRadToDeg;
  std::cout << "heading oscillation (std) on a straight leg, flat water: " << osc << " deg\n";
  EXPECT_GT(osc, 0.05);  // real transient rotation for the camera
  EXPECT_LT(osc, 3.0);   // but small
}

TEST(BoatOptions, RejectsAHullTooShallowForItsMass) {
  BoatOptions b;
  b.mass_kg = 2000;
  EXPECT_THROW(b.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace tamar::sim
