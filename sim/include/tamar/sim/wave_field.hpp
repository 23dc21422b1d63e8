// The one wave field: a pure function of (x, y, t) and the seed. The boat's physics samples it
// and the renderer draws it; nothing about waves lives anywhere else.
// Coordinates: world ENU (docs/conventions.md), metres, seconds; z up, mean water level z = 0.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace tamar::sim {

enum class WaveSpectrum { kPiersonMoskowitz, kJonswap };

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
  /// Surface at horizontal position (x, y) (m, world ENU) and time t (s).
  WaveSample sample(double x_m, double y_m, double t_s) const;
  /// Surface height only (fast path for hull sampling).
  double height(double x_m, double y_m, double t_s) const;
  const std::vector<WaveComponent>& components() const { return components_; }
  const WaveOptions& options() const { return options_; }

 private:
  WaveOptions options_;
  std::vector<WaveComponent> components_;
};

}  // namespace tamar::sim
