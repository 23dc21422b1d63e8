#include "tamar/estimator/mlesac.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>

#include "tamar/estimator/epipolar.hpp"

namespace tamar {
namespace {
constexpr double kDeg = M_PI / 180.0;

double angleOf(double c) { return std::acos(std::clamp(c, -1.0, 1.0)); }

/// The correspondences whose angle is below the cut-off.
std::vector<int> below(const std::vector<double>& angles, double cut) {
  std::vector<int> in;
  for (std::size_t i = 0; i < angles.size(); ++i)
    if (angles[i] < cut) in.push_back(static_cast<int>(i));
  return in;
}

/// The MLESAC hypothesis loop shared by estimate() (a position) and estimateDirection() (a
/// baseline direction): sample 3 of `pool`, solve, score the angles (`angles_for` fills `angles`);
/// the best so far is refit on its inliers (LO-RANSAC, beyond the paper: cheap, and it rescues
/// near-degenerate samples) and kept when the refit scores better; the iteration count adapts to
/// the inlier share of the pool. Returns the best hypothesis, nullopt when none scored.
template <class Sample, class Solve, class AnglesFor, class Score, class Needed>
std::optional<Eigen::Vector3d> hypothesisLoop(const std::vector<int>& pool, int max_iterations, double cut,
                                              std::vector<double>& angles, Sample sample3, Solve solve,
                                              AnglesFor angles_for, Score score, Needed required_iterations,
                                              int& iterations) {
  double best_ll = -std::numeric_limits<double>::infinity();
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  int needed = max_iterations;
  int it = 0;
  for (; it < needed && it < max_iterations; ++it) {
    int s[3];
    if (!sample3(s)) break;
    const std::optional<Eigen::Vector3d> h = solve(std::span<const int>(s, 3), false);
    if (!h) continue;
    angles_for(*h);
    double gamma = 0.0;
    const double ll = score(angles, &gamma);
    if (!(ll > best_ll)) continue;
    best_ll = ll;
    best = *h;
    const std::vector<int> in = below(angles, cut);
    if (in.size() >= 6) {
      if (const std::optional<Eigen::Vector3d> lo = solve(in, true)) {
        angles_for(*lo);
        const double ll_lo = score(angles, nullptr);
        if (ll_lo > best_ll) {
          best_ll = ll_lo;
          best = *lo;
        } else {
          angles_for(best);
        }
      }
    }
    const auto count = std::count_if(pool.begin(), pool.end(), [&](int i) { return angles[static_cast<std::size_t>(i)] < cut; });
    needed = required_iterations(static_cast<double>(count) / static_cast<double>(pool.size()));
  }
  iterations = it;
  if (!std::isfinite(best_ll)) return std::nullopt;
  return best;
}

}  // namespace

void MlesacOptions::validate() const {
  if (!(cutoff_deg >= 3.0 && cutoff_deg <= 7.0))
    throw std::invalid_argument("MlesacOptions.cutoff_deg must be in [3, 7] (cos 7 deg .. cos 3 deg)");
  if (!(inlier_sigma_deg > 0.0 && inlier_sigma_deg < cutoff_deg))
    throw std::invalid_argument("MlesacOptions.inlier_sigma_deg must be in (0, cutoff_deg)");
  if (min_iterations < 1) throw std::invalid_argument("MlesacOptions.min_iterations must be >= 1");
  if (max_iterations < min_iterations)
    throw std::invalid_argument("MlesacOptions.max_iterations must be >= min_iterations");
  if (!(confidence > 0.0 && confidence < 1.0)) throw std::invalid_argument("MlesacOptions.confidence must be in (0, 1)");
  if (em_iterations < 1) throw std::invalid_argument("MlesacOptions.em_iterations must be >= 1");
  if (!(min_sample_parallax_deg >= 0.0)) throw std::invalid_argument("MlesacOptions.min_sample_parallax_deg must be >= 0");
}

TranslationMlesac::TranslationMlesac(MlesacOptions options) : options_(options), rng_(options.seed) {
  options_.validate();
}

double TranslationMlesac::score(const std::vector<double>& angles, double* gamma_out) const {
  // Torr-Zisserman mixture. Angles beyond the cut-off are clamped to it (they are "outlier-like"
  // regardless of how far out), which bounds the influence of gross outliers.
  const double s = options_.inlier_sigma_deg * kDeg;
  const double cut = options_.cutoff_deg * kDeg;
  const double k_in = 2.0 / (std::sqrt(2.0 * M_PI) * s);
  const double p_out = 1.0 / M_PI;
  thread_local std::vector<double> p_in;
  p_in.resize(angles.size());
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const double a = std::min(angles[i], cut);
    p_in[i] = k_in * std::exp(-0.5 * a * a / (s * s));
  }
  double gamma = 0.5;
  for (int it = 0; it < options_.em_iterations; ++it) {
    double sum = 0.0;
    for (double p : p_in) sum += gamma * p / (gamma * p + (1.0 - gamma) * p_out);
    gamma = std::clamp(sum / static_cast<double>(std::max<std::size_t>(p_in.size(), 1)), 1e-6, 1.0 - 1e-6);
  }
  double ll = 0.0;
  for (double p : p_in) ll += std::log(gamma * p + (1.0 - gamma) * p_out);
  if (gamma_out) *gamma_out = gamma;
  return ll;
}

bool TranslationMlesac::sample3(const std::vector<int>& pool, int out[3]) {
  if (pool.size() < 3) return false;
  std::uniform_int_distribution<std::size_t> pick(0, pool.size() - 1);
  for (int tries = 0; tries < 100; ++tries) {
    out[0] = pool[pick(rng_)];
    out[1] = pool[pick(rng_)];
    out[2] = pool[pick(rng_)];
    if (out[0] != out[1] && out[0] != out[2] && out[1] != out[2]) return true;
  }
  return false;
}

int TranslationMlesac::requiredIterations(double w) const {
  const double w3 = w * w * w;
  if (w3 >= 1.0 - 1e-12) return options_.min_iterations;
  if (w3 <= 1e-12) return options_.max_iterations;
  const double n = std::log(1.0 - options_.confidence) / std::log(1.0 - w3);
  return std::clamp(static_cast<int>(std::ceil(n)), options_.min_iterations, options_.max_iterations);
}

MlesacResult TranslationMlesac::estimate(std::span<const KnownView> views, const Eigen::Matrix3d& R_world_cur,
                                         std::span<const Correspondence> corrs, const TranslationRows& rows,
                                         const std::optional<PositionPrior>& prior) {
  MlesacResult res;
  const std::size_t n = corrs.size();
  std::vector<Eigen::Matrix3d> R_home_cur(n);
  for (std::size_t i = 0; i < n; ++i)
    R_home_cur[i] = views[static_cast<std::size_t>(corrs[i].home)].R_world_cam.transpose() * R_world_cur;
  std::vector<int> all, pool;
  for (std::size_t i = 0; i < n; ++i) {
    if (!rows.usable[i]) continue;
    all.push_back(static_cast<int>(i));
    if (std::abs(parallaxAngle(R_home_cur[i], corrs[i])) >= options_.min_sample_parallax_deg * kDeg)
      pool.push_back(static_cast<int>(i));
  }
  if (all.size() < 3) return res;
  if (pool.size() < 8) pool = all;

  std::vector<double> angles(n);
  auto anglesFor = [&](const Eigen::Vector3d& p) {
    for (std::size_t i = 0; i < n; ++i) {
      const KnownView& h = views[static_cast<std::size_t>(corrs[i].home)];
      const Eigen::Vector3d b = h.R_world_cam.transpose() * (p - h.p_cam_in_world);
      angles[i] = rows.usable[i] ? angleOf(epipolarPlaneCosine(corrs[i].m_home, R_home_cur[i], corrs[i].m_cur, b))
                                 : M_PI;
    }
  };
  const double cut = options_.cutoff_deg * kDeg;
  const auto best_p = hypothesisLoop(
      pool, options_.max_iterations, cut, angles, [&](int* out) { return sample3(pool, out); },
      [&](std::span<const int> sample, bool refit) -> std::optional<Eigen::Vector3d> {
        const PositionSolution h = solvePosition(rows, sample, prior, refit);
        if (!h.ok) return std::nullopt;
        return h.p_cur_in_world;
      },
      anglesFor, [&](const std::vector<double>& a, double* g) { return score(a, g); },
      [&](double ratio) { return requiredIterations(ratio); }, res.iterations);
  if (!best_p) return res;
  Eigen::Vector3d p = *best_p;
  // Re-estimate on all inliers, twice (the inlier set of the refit can grow).
  for (int pass = 0; pass < 2; ++pass) {
    anglesFor(p);
    std::vector<int> in;
    for (std::size_t i = 0; i < n; ++i)
      if (angles[i] < cut) in.push_back(static_cast<int>(i));
    if (in.size() < 3) break;
    const PositionSolution fit = solvePosition(rows, in, prior, true);
    if (!fit.ok) break;
    p = fit.p_cur_in_world;
    res.condition_number = fit.condition_number;
  }
  anglesFor(p);
  res.p_cur_in_world = p;
  res.log_likelihood = score(angles, &res.mixing_weight);
  res.inlier.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) res.inlier[i] = angles[i] < cut ? 1 : 0;
  res.inliers = static_cast<int>(std::count(res.inlier.begin(), res.inlier.end(), 1));
  res.angle_rad = angles;
  res.ok = res.inliers >= 3;
  return res;
}

MlesacResult TranslationMlesac::estimateDirection(const Eigen::Matrix3d& R_home_cur,
                                                  std::span<const Correspondence> corrs, double min_parallax_rad) {
  MlesacResult res;
  const std::size_t n = corrs.size();
  std::vector<int> all, pool;
  for (std::size_t i = 0; i < n; ++i) {
    if (!unrotate(R_home_cur, corrs[i].m_cur)) continue;
    all.push_back(static_cast<int>(i));
    if (std::abs(parallaxAngle(R_home_cur, corrs[i])) >= options_.min_sample_parallax_deg * kDeg)
      pool.push_back(static_cast<int>(i));
  }
  if (all.size() < 3) return res;
  if (pool.size() < 8) pool = all;
  std::vector<double> angles(n);
  auto anglesFor = [&](const Eigen::Vector3d& b) {
    for (std::size_t i = 0; i < n; ++i)
      angles[i] = angleOf(epipolarPlaneCosine(corrs[i].m_home, R_home_cur, corrs[i].m_cur, b));
  };
  const double cut = options_.cutoff_deg * kDeg;
  const auto best_b = hypothesisLoop(
      pool, options_.max_iterations, cut, angles, [&](int* out) { return sample3(pool, out); },
      [&](std::span<const int> sample, bool) -> std::optional<Eigen::Vector3d> {
        const DirectionSolution h = solveBaselineDirection(R_home_cur, corrs, sample, 0.0, false);
        if (h.degenerate) return std::nullopt;
        return h.b_home_unit;
      },
      anglesFor, [&](const std::vector<double>& a, double* g) { return score(a, g); },
      [&](double ratio) { return requiredIterations(ratio); }, res.iterations);
  if (!best_b) return res;
  Eigen::Vector3d b = *best_b;
  DirectionSolution fit;
  for (int pass = 0; pass < 2; ++pass) {
    anglesFor(b);
    std::vector<int> in;
    for (std::size_t i = 0; i < n; ++i)
      if (angles[i] < cut) in.push_back(static_cast<int>(i));
    if (in.size() < 3) break;
    // Sign by cheirality vote over all inliers (the outliers would only add noise to the vote).
    std::vector<Correspondence> inliers;
    inliers.reserve(in.size());
    for (int i : in) inliers.push_back(corrs[static_cast<std::size_t>(i)]);
    fit = solveBaselineDirection(R_home_cur, inliers, {}, min_parallax_rad);
    if (fit.degenerate) break;
    b = fit.b_home_unit;
    res.condition_number = fit.singular_ratio > 0.0 ? 1.0 / fit.singular_ratio : 0.0;
  }
  anglesFor(b);
  res.b_home_unit = fit.degenerate ? Eigen::Vector3d::Zero() : b;
  res.log_likelihood = score(angles, &res.mixing_weight);
  res.inlier.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) res.inlier[i] = angles[i] < cut ? 1 : 0;
  res.inliers = static_cast<int>(std::count(res.inlier.begin(), res.inlier.end(), 1));
  res.angle_rad = angles;
  res.ok = !fit.degenerate && res.inliers >= 3;
  return res;
}

}  // namespace tamar
