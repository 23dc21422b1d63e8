// Wave field: a sum of directional components drawn from a JONSWAP or Pierson-Moskowitz
// spectrum, evaluated in Gerstner (trochoidal) form. One frequency per component with its own
// direction ("single direction per frequency"), so the field is ergodic and never repeats.
#include "tamar/sim/wave_field.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

namespace tamar::sim {
namespace {

constexpr double kG = 9.80665;
constexpr double kPi = std::numbers::pi;

// Unnormalised spectral shape: Pierson-Moskowitz omega^-5 exp(-5/4 (wp/w)^4), times the JONSWAP
// peak enhancement gamma^r, r = exp(-(w - wp)^2 / (2 sigma^2 wp^2)), sigma 0.07 / 0.09.
double spectralShape(const WaveOptions& o, double w) {
  const double wp = 2.0 * kPi / o.peak_period_s;
  if (w <= 0) return 0.0;
  double s = std::pow(w, -5.0) * std::exp(-1.25 * std::pow(wp / w, 4.0));
  if (o.spectrum == WaveSpectrum::kJonswap) {
    const double sigma = w <= wp ? 0.07 : 0.09;
    const double r = std::exp(-(w - wp) * (w - wp) / (2.0 * sigma * sigma * wp * wp));
    s *= std::pow(o.jonswap_gamma, r);
  }
  return s;
}

constexpr double kBandLow = 0.5;   // band [0.5, 4] wp holds > 99 % of the energy
constexpr double kBandHigh = 4.0;

double shapeIntegral(const WaveOptions& o) {
  const double wp = 2.0 * kPi / o.peak_period_s;
  const int n = 4000;
  const double lo = kBandLow * wp, hi = kBandHigh * wp, dw = (hi - lo) / n;
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += spectralShape(o, lo + (i + 0.5) * dw) * dw;
  return sum;
}

}  // namespace

void WaveOptions::validate() const {
  auto bad = [](const std::string& field, const std::string& why) {
    throw std::invalid_argument("WaveOptions." + field + ": " + why);
  };
  if (!(significant_height_m >= 0.0 && significant_height_m <= 3.0)) bad("significant_height_m", "must be in [0, 3]");
  if (!(peak_period_s >= 1.0 && peak_period_s <= 20.0)) bad("peak_period_s", "must be in [1, 20]");
  if (!(std::isfinite(direction_deg))) bad("direction_deg", "must be finite");
  if (!(spreading_exponent >= 0.0 && spreading_exponent <= 100.0)) bad("spreading_exponent", "must be in [0, 100]");
  if (!(jonswap_gamma >= 1.0 && jonswap_gamma <= 10.0)) bad("jonswap_gamma", "must be in [1, 10]");
  if (components < 1 || components > 1024) bad("components", "must be in [1, 1024]");
  if (!(depth_m >= 0.5)) bad("depth_m", "must be >= 0.5");
  if (!(steepness >= 0.0 && steepness <= 1.0)) bad("steepness", "must be in [0, 1]");
}

double dispersionWavenumber(double omega, double depth_m) {
  double k = omega * omega / kG;  // deep water
  if (k * depth_m > 20.0) return k;
  for (int i = 0; i < 50; ++i) {  // Newton on f(k) = g k tanh(k d) - w^2
    const double t = std::tanh(k * depth_m);
    const double f = kG * k * t - omega * omega;
    const double df = kG * t + kG * k * depth_m * (1.0 - t * t);
    const double step = f / df;
    k -= step;
    if (std::fabs(step) < 1e-14 * k) break;
  }
  return k;
}

double waveSpectralDensity(const WaveOptions& o, double w) {
  if (o.spectrum == WaveSpectrum::kRegular) return 0.0;  // a line, not a density
  const double m0 = std::pow(o.significant_height_m / 4.0, 2.0);
  return m0 * spectralShape(o, w) / shapeIntegral(o);
}

WaveField::WaveField(const WaveOptions& options, std::uint64_t seed) : options_(options) {
  options_.validate();
  if (options_.significant_height_m <= 0.0) return;  // flat water: no components
  std::mt19937_64 rng(seed ^ 0x5741564546494C44ULL);  // "WAVEFILD": the wave stream of the seed
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const bool regular = options_.spectrum == WaveSpectrum::kRegular;
  const int n = regular ? 1 : options_.components;
  const double wp = 2.0 * kPi / options_.peak_period_s;
  const double lo = kBandLow * wp, hi = kBandHigh * wp, dw = (hi - lo) / n;
  const double mean_dir = (90.0 - options_.direction_deg) * kPi / 180.0;  // ENU, ccw from east
  double sum_var = 0.0;
  components_.reserve(n);
  for (int i = 0; i < n; ++i) {
    WaveComponent c{};
    c.omega_radps = lo + (i + unit(rng)) * dw;  // jittered inside its bin
    c.amplitude_m = std::sqrt(2.0 * spectralShape(options_, c.omega_radps) * dw);
    if (regular) {
      c.omega_radps = wp;
      c.amplitude_m = 1.0;  // scaled below
    }
    c.wavenumber_radpm = dispersionWavenumber(c.omega_radps, options_.depth_m);
    // Direction from D(theta) ~ cos^(2s)(theta / 2) on [-pi, pi] by rejection.
    double dtheta = 0.0;
    for (int tries = 0; tries < 10000; ++tries) {
      dtheta = (2.0 * unit(rng) - 1.0) * kPi;
      if (unit(rng) <= std::pow(std::cos(dtheta / 2.0), 2.0 * options_.spreading_exponent)) break;
    }
    if (regular) dtheta = 0.0;
    c.direction_rad = mean_dir + dtheta;
    c.phase_rad = 2.0 * kPi * unit(rng);
    sum_var += 0.5 * c.amplitude_m * c.amplitude_m;
    components_.push_back(c);
  }
  // Scale so that the variance is exactly (Hs/4)^2 (Hs = 4 sqrt(m0)).
  const double scale = std::sqrt(std::pow(options_.significant_height_m / 4.0, 2.0) / sum_var);
  double sum_ak = 0.0;
  for (auto& c : components_) {
    c.amplitude_m *= scale;
    kx_.push_back(c.wavenumber_radpm * std::cos(c.direction_rad));
    ky_.push_back(c.wavenumber_radpm * std::sin(c.direction_rad));
    sum_ak += c.amplitude_m * c.wavenumber_radpm;
  }
  // Gerstner crests loop when sum Q a k exceeds 1; keep a margin.
  q_ = std::min(options_.steepness, sum_ak > 0 ? 0.9 / sum_ak : options_.steepness);
  for (std::size_t i = 0; i < components_.size(); ++i) {
    const WaveComponent& c = components_[i];
    const double ux = kx_[i] / c.wavenumber_radpm, uy = ky_[i] / c.wavenumber_radpm;
    const double aw = c.amplitude_m * c.omega_radps;
    terms_.push_back({c.amplitude_m * kx_[i], c.amplitude_m * ky_[i], q_ * c.amplitude_m,
                      q_ * c.amplitude_m * ux, q_ * c.amplitude_m * uy, aw, q_ * aw * ux, q_ * aw * uy});
  }
}

double WaveField::heightVariance() const {
  double v = 0;
  for (const auto& c : components_) v += 0.5 * c.amplitude_m * c.amplitude_m;
  return v;
}

// Particle at rest position (x, y): phase theta = k.x - w t + phase;
//   elevation  h = sum a cos(theta)
//   displacement D = -Q sum a khat sin(theta)   (trochoid: crests sharpen, troughs flatten)
//   velocity   (Q a w khat cos(theta), a w sin(theta))
//   slope      dh/dx = -sum a kx sin(theta)  (of the linear surface)
WaveSample WaveField::sample(double x, double y, double t) const {
  WaveSample s{0.0, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), Eigen::Vector3d::Zero()};
  for (std::size_t i = 0; i < components_.size(); ++i) {
    const WaveComponent& c = components_[i];
    const Terms& k = terms_[i];
    const double th = kx_[i] * x + ky_[i] * y - c.omega_radps * t + c.phase_rad;
    const double ct = std::cos(th), st = std::sin(th);
    s.height_m += c.amplitude_m * ct;
    s.slope.x() -= k.a_kx * st;
    s.slope.y() -= k.a_ky * st;
    s.displacement_m.x() -= k.qa_ux * st;
    s.displacement_m.y() -= k.qa_uy * st;
    s.velocity_mps.x() += k.qaw_ux * ct;
    s.velocity_mps.y() += k.qaw_uy * ct;
    s.velocity_mps.z() += k.aw * st;
  }
  return s;
}

WaveSample WaveField::sampleAtWorldPoint(double x, double y, double t) const {
  if (components_.empty()) return sample(x, y, t);
  // Find the rest position r with r + D(r) = (x, y); D is a contraction (sum Q a k < 1).
  // Two fixed-point steps: the error shrinks by sum(Q a k) < 0.9 each, and is tiny for real seas.
  const Eigen::Vector2d target(x, y);
  Eigen::Vector2d r = target - displacement(x, y, t);
  if (q_ > 0.0) r = target - displacement(r.x(), r.y(), t);
  return sample(r.x(), r.y(), t);
}

Eigen::Vector2d WaveField::displacement(double x, double y, double t) const {
  Eigen::Vector2d d = Eigen::Vector2d::Zero();
  if (q_ <= 0.0) return d;
  for (std::size_t i = 0; i < components_.size(); ++i) {
    const WaveComponent& c = components_[i];
    const double st = std::sin(kx_[i] * x + ky_[i] * y - c.omega_radps * t + c.phase_rad);
    const double f = terms_[i].qa * st / c.wavenumber_radpm;
    d.x() -= f * kx_[i];
    d.y() -= f * ky_[i];
  }
  return d;
}

double WaveField::height(double x, double y, double t) const { return sampleAtWorldPoint(x, y, t).height_m; }

}  // namespace tamar::sim
