// The one wave field: a pure function of (x, y, t) and the seed. The boat's physics samples it
// and the renderer draws it; nothing about waves lives anywhere else.
// Coordinates: world ENU (docs/conventions.md), metres, seconds; z up, mean water level z = 0.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace tamar::sim {

/// kRegular: one long-crested sinusoid at the peak period travelling in `direction_deg` with the
/// same variance (amplitude Hs / (2 sqrt 2)) — for calibration and response tests.
enum class WaveSpectrum { kPiersonMoskowitz, kJonswap, kRegular };

struct WaveOptions {
  WaveSpectrum spectrum = WaveSpectrum::kJonswap;
  double significant_height_m = 0.3;  ///< Hs = 4 sqrt(m0); 0 gives flat water
  double peak_period_s = 3.0;         ///< Tp
  double direction_deg = 0.0;         ///< mean direction the waves travel to, clockwise from north
  double spreading_exponent = 8.0;    ///< cos^(2s) directional spreading
  double jonswap_gamma = 3.3;         ///< peak enhancement (JONSWAP only)
  int components = 64;                ///< number of directional components
  double depth_m = 1000.0;            ///< water depth for dispersion (large = deep water)
  double steepness = 0.6;             ///< Gerstner horizontal-displacement factor Q in [0, 1]
  void validate() const;              ///< throws std::invalid_argument naming the field
};

/// One sinusoidal component: elevation a cos(k.x - w t + phase).
struct WaveComponent {
  double amplitude_m;
  double wavenumber_radpm;  ///< |k|
  double omega_radps;       ///< angular frequency, from the dispersion relation
  double direction_rad;     ///< direction of travel, counter-clockwise from east (ENU x)
  double phase_rad;
};

/// Deep/finite-depth dispersion: the wavenumber k (rad/m) with omega^2 = g k tanh(k depth).
double dispersionWavenumber(double omega_radps, double depth_m);

/// The one-sided frequency spectrum S(omega) (m^2 s/rad) of `options` (JONSWAP or
/// Pierson-Moskowitz shape), scaled so its integral over omega is (Hs/4)^2.
double waveSpectralDensity(const WaveOptions& options, double omega_radps);

/// Surface state at one horizontal point.
struct WaveSample {
  double height_m;              ///< surface elevation above mean level
  Eigen::Vector2d slope;        ///< (dh/dx, dh/dy)
  Eigen::Vector2d displacement_m;  ///< Gerstner horizontal displacement of the surface particle
  Eigen::Vector3d velocity_mps;    ///< orbital velocity of the surface particle
};

class WaveField {
 public:
  WaveField(const WaveOptions& options, std::uint64_t seed);
  /// The surface particle whose rest position is (x, y) (m, world ENU) at time t (s): its
  /// elevation, the slope there, its Gerstner horizontal displacement (the particle sits at
  /// (x, y) + displacement_m) and its velocity. This is the form a renderer displaces a grid with.
  WaveSample sample(double x_m, double y_m, double t_s) const;
  /// Surface height at the world point (x, y): the Gerstner displacement is inverted (fixed-point
  /// iteration), so this is the height of the surface the renderer draws at (x, y). Used by the hull.
  double height(double x_m, double y_m, double t_s) const;
  /// Height and particle velocity at the world point (x, y) (hull sampling: buoyancy and drag).
  WaveSample sampleAtWorldPoint(double x_m, double y_m, double t_s) const;
  /// Variance of the elevation, sum a_i^2 / 2 (m^2): (Hs/4)^2 by construction.
  double heightVariance() const;
  /// Gerstner factor actually used (the option, reduced if needed so that crests never loop).
  double effectiveSteepness() const { return q_; }
  const std::vector<WaveComponent>& components() const { return components_; }
  const WaveOptions& options() const { return options_; }

 private:
  Eigen::Vector2d displacement(double x_m, double y_m, double t_s) const;
  WaveOptions options_;
  std::vector<WaveComponent> components_;
  std::vector<double> kx_, ky_;  // wavenumber vector of each component (rad/m)
  double q_ = 0.0;
  /// Per component, the products sample() needs, formed once in the order sample() used to form
  /// them each call (so the results are bit for bit those of the plain formulas).
  struct Terms {
    double a_kx, a_ky;         ///< a kx; a ky
    double qa, qa_ux, qa_uy;   ///< Q a; Q a kx/k; Q a ky/k
    double aw, qaw_ux, qaw_uy; ///< a w; Q a w kx/k; Q a w ky/k
  };
  std::vector<Terms> terms_;
};

}  // namespace tamar::sim
