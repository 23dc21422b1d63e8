// Pairing the poses of two trajectories.
//
// By timestamp (as evo's `associate_trajectories`): every pose of the trajectory with fewer poses
// is matched to the nearest-in-time pose of the other, and the pair is kept when
// |t_ref - (t_est + offset)| <= max_diff. By index when either trajectory has no timestamps
// (KITTI without a times file): then both must have the same number of poses.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "tamar/eval/trajectory.hpp"

namespace tamar::eval {

struct AssociationOptions {
  double max_diff_s = 0.01;  ///< largest accepted time difference of a pair (s); evo's default
  double offset_s = 0.0;     ///< added to the estimate's timestamps before matching (s)

  /// Throws std::invalid_argument naming the field when a value is unusable.
  void validate() const;
};

struct Association {
  bool by_index = false;              ///< true: paired by index, not by time
  std::vector<std::size_t> ref_index;  ///< pair k is (ref.poses[ref_index[k]], est.poses[est_index[k]])
  std::vector<std::size_t> est_index;
  std::size_t unmatched = 0;          ///< poses of the shorter trajectory with no partner
};

/// Pairs `ref` and `est`. Throws std::invalid_argument when pairing by index with different
/// sizes, or when no pair is found (message gives both time ranges and the tolerance).
Association associate(const Trajectory& ref, const Trajectory& est, const AssociationOptions& options);

}  // namespace tamar::eval
