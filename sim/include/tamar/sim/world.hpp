// The world that moves under the boat: a tidal stream (a seeded field of position and time) and
// the wind (a mean plus seeded gusts). Both are pure functions of their inputs once constructed,
// so the physics, the truth and any test read one and the same field. Channel geometry comes
// from the scenario (the `current.axis_enu_m` polyline, by default the route), never from scenes/.
//
// Frames and units: world ENU (x east, y north), metres, seconds of simulation time, m/s.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace tamar::sim {

/// The tidal stream. Along the channel axis it is
///   v = speed_mps * cos(2 pi (tide_time_h + t / 3600) / 12.42) * g(s) * f(n) * tangent(s) + eddies,
/// with s the arc length along the axis, n the distance across it, f(n) = 1 - (2 n / width_m)^2
/// (slack at the banks, |n| >= width_m / 2), and g(s) = 1 + variation * (seeded sum of sinusoids
/// of wavelength about wavelength_m, zero mean, unit RMS): narrows and bends. tide_time_h is the
/// time in the M2 cycle (12.42 h) from the peak of the stream along the axis (the direction the
/// axis is listed in): 0 = peak along the axis, 3.1 = slack, 6.2 = peak against it.
struct CurrentOptions {
  double speed_mps = 0.0;                  ///< peak stream on the channel axis (0: still water)
  std::vector<Eigen::Vector2d> axis_enu_m;  ///< channel centre line; empty = the route's waypoints
  double width_m = 120.0;                  ///< bank to bank (the cross-channel profile)
  double variation = 0.0;                  ///< RMS relative along-channel change of the stream, [0, 0.8]
  double wavelength_m = 150.0;             ///< of the along-channel changes
  double tide_time_h = 0.0;                ///< time within the M2 cycle at t = 0 (h)
  double turbulence_mps = 0.0;             ///< RMS of the eddies (per horizontal axis)
  double turbulence_tau_s = 20.0;          ///< their correlation time
  double turbulence_length_m = 25.0;       ///< their size
  void validate() const;                   ///< throws std::invalid_argument("current.x: why")
};

/// Wind: `direction_deg` is where it blows FROM (clockwise from north, as forecasts give it).
/// Gusts are a zero-mean Gauss-Markov-like process (exponential correlation, time gust_tau_s),
/// along the mean wind with gust_std_mps and across it with half of that.
struct WindOptions {
  double speed_mps = 0.0;      ///< mean wind speed at the boat (0: calm)
  double direction_deg = 0.0;  ///< from, clockwise from north
  double gust_std_mps = 0.0;   ///< standard deviation of the along-wind gusts
  double gust_tau_s = 8.0;     ///< correlation time of the gusts
  void validate() const;       ///< throws std::invalid_argument("wind.x: why")
};

/// A sum of random Fourier modes with an exponential time correlation exp(-|dt| / tau) and a
/// Gaussian spatial one of scale `length_m` (0: uniform in space): seeded, pure, zero mean, unit
/// variance (approximately Gaussian for the number of modes used).
class RandomModes {
 public:
  RandomModes() = default;
  RandomModes(std::uint64_t seed, double tau_s, double length_m, int modes = 48);
  double at(double x_m, double y_m, double t_s) const;

 private:
  struct Mode {
    double kx, ky, omega, phase;
  };
  std::vector<Mode> modes_;
  double amplitude_ = 0.0;
};

class TidalStream {
 public:
  /// `route` is the default axis when options.axis_enu_m is empty.
  TidalStream(const CurrentOptions& options, const std::vector<Eigen::Vector2d>& route, std::uint64_t seed);
  /// The stream at a point (m/s, world ENU, horizontal).
  Eigen::Vector2d velocityAt(double x_m, double y_m, double t_s) const;
  /// cos(2 pi (tide_time_h + t/3600) / 12.42): the sign and size of the tide at t.
  double tideFactor(double t_s) const;
  /// Arc length along the axis, signed distance across it (left positive) and the unit tangent
  /// of the nearest point on the axis.
  void project(double x_m, double y_m, double& s_m, double& n_m, Eigen::Vector2d& tangent) const;
  /// The along-channel factor g(s).
  double alongFactor(double s_m) const;
  const std::vector<Eigen::Vector2d>& axis() const { return axis_; }
  const CurrentOptions& options() const { return o_; }

 private:
  CurrentOptions o_;
  std::vector<Eigen::Vector2d> axis_;
  std::vector<double> cum_m_;
  std::vector<double> k_, phase_;  ///< along-channel modes
  double g_norm_ = 0.0;
  RandomModes eddy_x_, eddy_y_;
};

class Wind {
 public:
  Wind(const WindOptions& options, std::uint64_t seed);
  /// Velocity of the air (m/s, world ENU, horizontal: where it blows TO).
  Eigen::Vector2d velocityAt(double t_s) const;
  const WindOptions& options() const { return o_; }

 private:
  WindOptions o_;
  Eigen::Vector2d dir_to_;
  RandomModes along_, across_;
};

}  // namespace tamar::sim
