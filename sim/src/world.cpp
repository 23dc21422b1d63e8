#include "tamar/sim/world.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

namespace tamar::sim {
namespace {

constexpr double kM2PeriodH = 12.4206;  // principal lunar semidiurnal

void require(bool ok, const std::string& key, const char* why) {
  if (!ok) throw std::invalid_argument(key + ": " + why);
}

}  // namespace

void CurrentOptions::validate() const {
  require(std::isfinite(speed_mps) && speed_mps >= 0.0 && speed_mps <= 5.0, "current.speed_mps", "must be in [0, 5]");
  for (std::size_t i = 1; i < axis_enu_m.size(); ++i)
    require((axis_enu_m[i] - axis_enu_m[i - 1]).norm() > 1.0, "current.axis_enu_m",
            "consecutive points must be more than 1 m apart");
  require(axis_enu_m.empty() || axis_enu_m.size() >= 2, "current.axis_enu_m", "needs at least 2 points (or none: the route)");
  require(std::isfinite(width_m) && width_m >= 5.0 && width_m <= 20000.0, "current.width_m", "must be in [5, 20000]");
  require(std::isfinite(variation) && variation >= 0.0 && variation <= 0.8, "current.variation", "must be in [0, 0.8]");
  require(std::isfinite(wavelength_m) && wavelength_m >= 10.0 && wavelength_m <= 1e5, "current.wavelength_m",
          "must be in [10, 100000]");
  require(std::isfinite(tide_time_h) && tide_time_h >= 0.0 && tide_time_h < kM2PeriodH, "current.tide_time_h",
          "must be in [0, 12.42) (the M2 cycle)");
  require(std::isfinite(turbulence_mps) && turbulence_mps >= 0.0 && turbulence_mps <= 2.0, "current.turbulence_mps",
          "must be in [0, 2]");
  require(std::isfinite(turbulence_tau_s) && turbulence_tau_s >= 0.5 && turbulence_tau_s <= 3600.0,
          "current.turbulence_tau_s", "must be in [0.5, 3600]");
  require(std::isfinite(turbulence_length_m) && turbulence_length_m >= 1.0 && turbulence_length_m <= 1e4,
          "current.turbulence_length_m", "must be in [1, 10000]");
}

void WindOptions::validate() const {
  require(std::isfinite(speed_mps) && speed_mps >= 0.0 && speed_mps <= 40.0, "wind.speed_mps", "must be in [0, 40]");
  require(std::isfinite(direction_deg) && direction_deg >= 0.0 && direction_deg < 360.0, "wind.direction_deg",
          "must be in [0, 360) (where it blows from, clockwise from north)");
  require(std::isfinite(gust_std_mps) && gust_std_mps >= 0.0 && gust_std_mps <= 15.0, "wind.gust_std_mps",
          "must be in [0, 15]");
  require(std::isfinite(gust_tau_s) && gust_tau_s >= 0.5 && gust_tau_s <= 600.0, "wind.gust_tau_s", "must be in [0.5, 600]");
}

RandomModes::RandomModes(std::uint64_t seed, double tau_s, double length_m, int modes) {
  std::mt19937_64 rng(seed);
  std::cauchy_distribution<double> omega(0.0, 1.0 / tau_s);  // exp(-|dt| / tau) correlation
  std::normal_distribution<double> k(0.0, length_m > 0.0 ? 1.0 / length_m : 0.0);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);
  for (int i = 0; i < modes; ++i) {
    Mode m;
    m.kx = length_m > 0.0 ? k(rng) : 0.0;
    m.ky = length_m > 0.0 ? k(rng) : 0.0;
    // The Cauchy tail reaches frequencies no boat responds to; keep below 2 Hz.
    m.omega = std::clamp(omega(rng), -4.0 * std::numbers::pi, 4.0 * std::numbers::pi);
    m.phase = phase(rng);
    modes_.push_back(m);
  }
  amplitude_ = std::sqrt(2.0 / modes);
}

double RandomModes::at(double x, double y, double t) const {
  double s = 0.0;
  for (const Mode& m : modes_) s += std::cos(m.kx * x + m.ky * y - m.omega * t + m.phase);
  return amplitude_ * s;
}

TidalStream::TidalStream(const CurrentOptions& options, const std::vector<Eigen::Vector2d>& route, std::uint64_t seed)
    : o_(options), axis_(options.axis_enu_m.empty() ? route : options.axis_enu_m) {
  o_.validate();
  if (axis_.size() < 2) throw std::invalid_argument("current.axis_enu_m: needs at least 2 points");
  cum_m_.push_back(0.0);
  for (std::size_t i = 1; i < axis_.size(); ++i) cum_m_.push_back(cum_m_.back() + (axis_[i] - axis_[i - 1]).norm());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.4, 0.4), phase(0.0, 2.0 * std::numbers::pi);
  for (int i = 0; i < 3; ++i) {
    k_.push_back(2.0 * std::numbers::pi / (o_.wavelength_m * std::exp(u(rng))));
    phase_.push_back(phase(rng));
  }
  g_norm_ = std::sqrt(2.0 / 3.0);  // three unit sinusoids: unit RMS
  eddy_x_ = RandomModes(seed ^ 0x9e3779b97f4a7c15ULL, o_.turbulence_tau_s, o_.turbulence_length_m);
  eddy_y_ = RandomModes(seed ^ 0xc2b2ae3d27d4eb4fULL, o_.turbulence_tau_s, o_.turbulence_length_m);
}

double TidalStream::tideFactor(double t_s) const {
  return std::cos(2.0 * std::numbers::pi * (o_.tide_time_h + t_s / 3600.0) / kM2PeriodH);
}

double TidalStream::alongFactor(double s) const {
  double v = 0.0;
  for (std::size_t i = 0; i < k_.size(); ++i) v += std::sin(k_[i] * s + phase_[i]);
  return std::max(0.2, 1.0 + o_.variation * g_norm_ * v);
}

void TidalStream::project(double x, double y, double& s_out, double& n_out, Eigen::Vector2d& t_out) const {
  const Eigen::Vector2d p(x, y);
  double best = std::numeric_limits<double>::infinity();
  const std::size_t last = axis_.size() - 2;
  for (std::size_t i = 0; i <= last; ++i) {
    const Eigen::Vector2d a = axis_[i], d = axis_[i + 1] - axis_[i];
    const double len = d.norm();
    const Eigen::Vector2d t = d / len;
    double u = (p - a).dot(t);
    // The first and last segments extend straight beyond the ends.
    if (i > 0) u = std::max(u, 0.0);
    if (i < last) u = std::min(u, len);
    const Eigen::Vector2d q = a + u * t;
    const double dist = (p - q).norm();
    if (dist < best) {
      best = dist;
      s_out = cum_m_[i] + u;
      n_out = t.x() * (p.y() - q.y()) - t.y() * (p.x() - q.x());
      t_out = t;
    }
  }
}

Eigen::Vector2d TidalStream::velocityAt(double x, double y, double t_s) const {
  if (o_.speed_mps == 0.0 && o_.turbulence_mps == 0.0) return Eigen::Vector2d::Zero();
  double s = 0, n = 0;
  Eigen::Vector2d tangent;
  project(x, y, s, n, tangent);
  const double q = 2.0 * n / o_.width_m;
  const double f = std::max(0.0, 1.0 - q * q);  // slack at the banks
  if (f == 0.0) return Eigen::Vector2d::Zero();
  Eigen::Vector2d v = o_.speed_mps * tideFactor(t_s) * alongFactor(s) * f * tangent;
  if (o_.turbulence_mps > 0.0)
    v += o_.turbulence_mps * f * Eigen::Vector2d(eddy_x_.at(x, y, t_s), eddy_y_.at(x, y, t_s));
  return v;
}

Wind::Wind(const WindOptions& options, std::uint64_t seed)
    : o_(options),
      along_(seed, std::max(options.gust_tau_s, 0.5), 0.0),
      across_(seed ^ 0x2545f4914f6cdd1dULL, std::max(options.gust_tau_s, 0.5), 0.0) {
  o_.validate();
  const double from = o_.direction_deg * std::numbers::pi / 180.0;  // clockwise from north
  dir_to_ = -Eigen::Vector2d(std::sin(from), std::cos(from));
}

Eigen::Vector2d Wind::velocityAt(double t_s) const {
  if (o_.speed_mps == 0.0 && o_.gust_std_mps == 0.0) return Eigen::Vector2d::Zero();
  const Eigen::Vector2d across(-dir_to_.y(), dir_to_.x());
  const double u = o_.speed_mps + o_.gust_std_mps * along_.at(0, 0, t_s);
  const double w = 0.5 * o_.gust_std_mps * across_.at(0, 0, t_s);
  return u * dir_to_ + w * across;
}

}  // namespace tamar::sim
