#include "tamar/eval/metrics.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tamar::eval {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

void validateWindow(const std::optional<TimeWindow>& w, const char* who) {
  if (w && w->end_ns <= w->begin_ns) throw std::invalid_argument(std::string(who) + ".window: end must be after begin");
}

/// Associated pairs, restricted to the window (on the reference's clock) when given.
Association pairsInWindow(const Trajectory& ref, const Trajectory& est, const AssociationOptions& opts,
                          const std::optional<TimeWindow>& window) {
  Association a = associate(ref, est, opts);
  if (!window) return a;
  if (a.by_index) throw std::invalid_argument("a time window needs timestamps in both trajectories");
  Association w;
  w.unmatched = a.unmatched;
  for (std::size_t k = 0; k < a.ref_index.size(); ++k) {
    const TimeNs t = ref.poses[a.ref_index[k]].t_ns;
    if (t >= window->begin_ns && t <= window->end_ns) {
      w.ref_index.push_back(a.ref_index[k]);
      w.est_index.push_back(a.est_index[k]);
    }
  }
  if (w.ref_index.empty())
    throw std::invalid_argument("no associated pose pair inside the window [" + std::to_string(nsToSeconds(window->begin_ns)) +
                                ", " + std::to_string(nsToSeconds(window->end_ns)) + "] s");
  return w;
}

double rotationAngleDeg(const Eigen::Matrix3d& R) {
  const double c = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  return std::acos(c) * kRadToDeg;
}

Eigen::Isometry3d isometry(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

}  // namespace

void TruthOptions::validate() const {
  association.validate();
  validateWindow(window, "TruthOptions");
}
void AteOptions::validate() const {
  association.validate();
  validateWindow(window, "AteOptions");
}
void RpeOptions::validate() const {
  association.validate();
  validateWindow(window, "RpeOptions");
  for (double L : lengths_m)
    if (!(L > 0.0) || !std::isfinite(L)) throw std::invalid_argument("RpeOptions.lengths_m: every length must be > 0");
  if (!(length_tolerance > 0.0 && length_tolerance < 1.0))
    throw std::invalid_argument("RpeOptions.length_tolerance must be in (0, 1)");
}

TruthResult evaluateAgainstTruth(const Trajectory& truth, const Trajectory& estimate, const TruthOptions& options) {
  options.validate();
  const Association a = pairsInWindow(truth, estimate, options.association, options.window);
  const auto d_full = distanceTravelled(truth);
  TruthResult r;
  r.pairs_unmatched = a.unmatched;
  const double d0 = d_full[a.ref_index.front()];
  for (std::size_t k = 0; k < a.ref_index.size(); ++k) {
    const auto& pt = truth.poses[a.ref_index[k]];
    const auto& pe = estimate.poses[a.est_index[k]];
    r.t_ns.push_back(pt.t_ns);
    r.distance_m.push_back(d_full[a.ref_index[k]] - d0);
    r.error_m.push_back((pe.p_body_in_world_m - pt.p_body_in_world_m).norm());
  }
  r.stats = computeErrorStats(r.error_m);
  r.start_error_m = r.error_m.front();
  r.final_error_m = r.error_m.back();
  r.distance_travelled_m = r.distance_m.back();
  r.final_error_pct = r.distance_travelled_m > 0.0 ? 100.0 * r.final_error_m / r.distance_travelled_m : 0.0;
  return r;
}

AteResult evaluateAte(const Trajectory& reference, const Trajectory& estimate, const AteOptions& options) {
  options.validate();
  const Association a = pairsInWindow(reference, estimate, options.association, options.window);
  const auto n = static_cast<Eigen::Index>(a.ref_index.size());
  Eigen::Matrix3Xd p_ref(3, n), p_est(3, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    p_ref.col(k) = reference.poses[a.ref_index[static_cast<std::size_t>(k)]].p_body_in_world_m;
    p_est.col(k) = estimate.poses[a.est_index[static_cast<std::size_t>(k)]].p_body_in_world_m;
  }
  AteResult r;
  r.alignment = options.alignment;
  r.pairs_unmatched = a.unmatched;
  r.T_ref_est = alignUmeyama(p_est, p_ref, options.alignment);
  const bool rot = reference.has_orientation && estimate.has_orientation;
  std::vector<double> rot_err;
  double d = 0.0;
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    const Eigen::Vector3d aligned = r.T_ref_est.apply(p_est.col(k));
    if (k > 0) d += (p_ref.col(k) - p_ref.col(k - 1)).norm();
    r.t_ns.push_back(reference.poses[a.ref_index[ku]].t_ns);
    r.distance_m.push_back(d);
    r.reference_m.push_back(p_ref.col(k));
    r.estimate_aligned_m.push_back(aligned);
    r.error_m.push_back((p_ref.col(k) - aligned).norm());
    if (rot) {
      const Eigen::Matrix3d R_ref = reference.poses[a.ref_index[ku]].q_world_body.toRotationMatrix();
      const Eigen::Matrix3d R_est = r.T_ref_est.R_ref_est * estimate.poses[a.est_index[ku]].q_world_body.toRotationMatrix();
      rot_err.push_back(rotationAngleDeg(R_ref.transpose() * R_est));
    }
  }
  r.stats = computeErrorStats(r.error_m);
  if (rot) r.rotation_deg = computeErrorStats(rot_err);
  return r;
}

RpeResult evaluateRpe(const Trajectory& reference, const Trajectory& estimate, const RpeOptions& options) {
  options.validate();
  if (!reference.has_orientation || !estimate.has_orientation)
    throw std::invalid_argument("RPE needs orientations in both trajectories ('" +
                                (reference.has_orientation ? estimate.source : reference.source) + "' has none)");
  const Association a = pairsInWindow(reference, estimate, options.association, options.window);
  const std::size_t n = a.ref_index.size();
  Eigen::Matrix3Xd p_ref(3, static_cast<Eigen::Index>(n)), p_est(3, static_cast<Eigen::Index>(n));
  for (std::size_t k = 0; k < n; ++k) {
    p_ref.col(static_cast<Eigen::Index>(k)) = reference.poses[a.ref_index[k]].p_body_in_world_m;
    p_est.col(static_cast<Eigen::Index>(k)) = estimate.poses[a.est_index[k]].p_body_in_world_m;
  }
  const Similarity3 S = alignUmeyama(p_est, p_ref, options.alignment);
  std::vector<Eigen::Isometry3d> T_ref(n), T_est(n);
  std::vector<double> d(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    T_ref[k] = isometry(reference.poses[a.ref_index[k]].q_world_body.toRotationMatrix(), p_ref.col(static_cast<Eigen::Index>(k)));
    T_est[k] = isometry(S.R_ref_est * estimate.poses[a.est_index[k]].q_world_body.toRotationMatrix(),
                        S.apply(p_est.col(static_cast<Eigen::Index>(k))));
    if (k > 0) d[k] = d[k - 1] + (p_ref.col(static_cast<Eigen::Index>(k)) - p_ref.col(static_cast<Eigen::Index>(k - 1))).norm();
  }
  std::vector<double> lengths = options.lengths_m;
  if (lengths.empty())
    for (double f : {0.1, 0.2, 0.3, 0.4, 0.5}) lengths.push_back(f * d.back());
  RpeResult r;
  r.scale = S.scale;
  std::vector<double> all_trans, all_pct;
  for (double L : lengths) {
    if (!(L > 0.0)) continue;
    std::vector<double> trans, pct, rot;
    for (std::size_t i = 0; i < n; ++i) {
      // End pair: reference distance from i nearest to L, within tolerance * L (as rpg).
      const double target = d[i] + L;
      const auto it = std::lower_bound(d.begin() + static_cast<std::ptrdiff_t>(i), d.end(), target);
      std::size_t best = n;
      double best_err = options.length_tolerance * L;
      for (auto c : {it, it == d.begin() + static_cast<std::ptrdiff_t>(i) ? it : it - 1}) {
        if (c == d.end()) continue;
        const double e = std::abs(*c - target);
        if (e < best_err) {
          best_err = e;
          best = static_cast<std::size_t>(c - d.begin());
        }
      }
      if (best == n || best == i) continue;
      const Eigen::Isometry3d ref_ij = T_ref[i].inverse() * T_ref[best];
      const Eigen::Isometry3d est_ij = T_est[i].inverse() * T_est[best];
      const Eigen::Isometry3d err = ref_ij.inverse() * est_ij;
      const double t = err.translation().norm();
      trans.push_back(t);
      pct.push_back(100.0 * t / L);
      rot.push_back(rotationAngleDeg(err.linear()));
    }
    if (trans.empty()) continue;
    RpeLengthResult lr;
    lr.length_m = L;
    lr.translation_m = computeErrorStats(trans);
    lr.translation_pct = computeErrorStats(pct);
    lr.rotation_deg = computeErrorStats(rot);
    r.lengths.push_back(lr);
    all_trans.insert(all_trans.end(), trans.begin(), trans.end());
    all_pct.insert(all_pct.end(), pct.begin(), pct.end());
  }
  if (all_trans.empty())
    throw std::invalid_argument("RPE: no sub-trajectory of the requested lengths fits in '" + reference.source + "' (" +
                                std::to_string(d.back()) + " m)");
  r.translation_m = computeErrorStats(all_trans);
  r.drift_pct = computeErrorStats(all_pct).mean;
  return r;
}

}  // namespace tamar::eval
