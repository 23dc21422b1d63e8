// The field's standard measures beside the paper's: unaligned error against the true trajectory
// (what a navigator suffers), ATE after Umeyama alignment (as evo's APE, translation part), RPE
// over sub-trajectory lengths (as rpg_trajectory_evaluation) and drift in % of distance.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "tamar/eval/alignment.hpp"
#include "tamar/eval/association.hpp"
#include "tamar/eval/statistics.hpp"
#include "tamar/eval/trajectory.hpp"

namespace tamar::eval {

// ---- against truth, unaligned ----

struct TruthOptions {
  AssociationOptions association;
  std::optional<TimeWindow> window;  ///< e.g. the GPS outage; whole run when absent

  void validate() const;
};

struct TruthResult {
  std::vector<TimeNs> t_ns;          ///< truth timestamps of the pairs
  std::vector<double> distance_m;    ///< distance travelled along the truth since the start (of the window)
  std::vector<double> error_m;       ///< |p_est - p_truth|, 3D, no alignment
  ErrorStats stats;
  double start_error_m = 0.0;        ///< error at the first pair (window start)
  double final_error_m = 0.0;        ///< error at the last pair (window end)
  double distance_travelled_m = 0.0; ///< truth distance from the first to the last pair
  double final_error_pct = 0.0;      ///< 100 * final_error_m / distance_travelled_m
  std::size_t pairs_unmatched = 0;
};

/// Both need timestamps (or both lack them: pairing by index). Throws std::invalid_argument when
/// no pair falls in the window.
TruthResult evaluateAgainstTruth(const Trajectory& truth, const Trajectory& estimate, const TruthOptions& options);

// ---- ATE ----

struct AteOptions {
  Alignment alignment = Alignment::kSe3;
  AssociationOptions association;
  std::optional<TimeWindow> window;

  void validate() const;
};

struct AteResult {
  Alignment alignment = Alignment::kSe3;
  Similarity3 T_ref_est;                 ///< the alignment applied to the estimate
  std::vector<TimeNs> t_ns;              ///< reference timestamps of the pairs
  std::vector<double> distance_m;        ///< along the associated reference positions
  std::vector<Eigen::Vector3d> reference_m, estimate_aligned_m;
  std::vector<double> error_m;           ///< |p_ref - T(p_est)|
  ErrorStats stats;                      ///< translation error (m): evo's APE translation part
  std::optional<ErrorStats> rotation_deg;  ///< angle of R_ref^T R R_est (deg), when both have orientation
  std::size_t pairs_unmatched = 0;
};

AteResult evaluateAte(const Trajectory& reference, const Trajectory& estimate, const AteOptions& options);

// ---- RPE and drift ----

struct RpeOptions {
  Alignment alignment = Alignment::kSe3;  ///< applied first; only its scale changes relative poses
  std::vector<double> lengths_m;          ///< sub-trajectory lengths; empty: 10,20,30,40,50 % of the reference length
  double length_tolerance = 0.2;          ///< end pose: nearest in distance to d_i + L within this fraction of L
  AssociationOptions association;
  std::optional<TimeWindow> window;

  void validate() const;
};

struct RpeLengthResult {
  double length_m = 0.0;
  ErrorStats translation_m;              ///< |translation of T_err|
  ErrorStats translation_pct;            ///< 100 * translation / L
  std::optional<ErrorStats> rotation_deg;
};

struct RpeResult {
  std::vector<RpeLengthResult> lengths;  ///< lengths with at least one sub-trajectory
  ErrorStats translation_m;              ///< all sub-trajectories of all lengths pooled
  double drift_pct = 0.0;                ///< mean of translation_pct over all sub-trajectories
  double scale = 1.0;                    ///< the alignment's scale applied to the estimate
};

/// For each start pair i and length L, the end pair j is the one whose reference distance from
/// i is nearest to L (within tolerance * L); T_err = (T_ref_i^-1 T_ref_j)^-1 (T_est_i^-1 T_est_j)
/// with the estimate's translation scaled by the alignment's scale. Needs orientation in both
/// (throws std::invalid_argument otherwise, or when no length has a sub-trajectory).
RpeResult evaluateRpe(const Trajectory& reference, const Trajectory& estimate, const RpeOptions& options);

}  // namespace tamar::eval
