#include "tamar/eval/association.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tamar::eval {

void AssociationOptions::validate() const {
  if (!(max_diff_s >= 0.0) || !std::isfinite(max_diff_s))
    throw std::invalid_argument("AssociationOptions.max_diff_s must be finite and >= 0");
  if (!std::isfinite(offset_s)) throw std::invalid_argument("AssociationOptions.offset_s must be finite");
}

Association associate(const Trajectory& ref, const Trajectory& est, const AssociationOptions& options) {
  options.validate();
  Association a;
  if (ref.poses.empty() || est.poses.empty())
    throw std::invalid_argument("cannot associate: '" + (ref.poses.empty() ? ref.source : est.source) + "' has no poses");
  if (!ref.has_timestamps || !est.has_timestamps) {
    if (ref.poses.size() != est.poses.size())
      throw std::invalid_argument("pairing by index (a trajectory has no timestamps) needs equal sizes: '" + ref.source +
                                  "' has " + std::to_string(ref.poses.size()) + " poses, '" + est.source + "' has " +
                                  std::to_string(est.poses.size()));
    a.by_index = true;
    for (std::size_t k = 0; k < ref.poses.size(); ++k) {
      a.ref_index.push_back(k);
      a.est_index.push_back(k);
    }
    return a;
  }
  // As evo: the trajectory with fewer poses is matched into the longer one, nearest in time.
  const bool est_longer = est.poses.size() > ref.poses.size();
  const Trajectory& shorter = est_longer ? ref : est;
  const Trajectory& longer = est_longer ? est : ref;
  const TimeNs offset_ns = secondsToNs(options.offset_s);
  // Time of a pose of `longer` / `shorter` on the reference clock.
  auto longer_t = [&](std::size_t k) { return longer.poses[k].t_ns + (est_longer ? offset_ns : 0); };
  auto shorter_t = [&](std::size_t k) { return shorter.poses[k].t_ns + (est_longer ? 0 : offset_ns); };
  const TimeNs max_diff_ns = secondsToNs(options.max_diff_s);
  std::size_t lo = 0;
  for (std::size_t i = 0; i < shorter.poses.size(); ++i) {
    const TimeNs t = shorter_t(i);
    // longer is non-decreasing in time: advance to the first pose not before t.
    while (lo < longer.poses.size() && longer_t(lo) < t) ++lo;
    std::size_t best = longer.poses.size();
    TimeNs best_diff = 0;
    for (std::size_t c : {lo == 0 ? std::size_t{0} : lo - 1, lo}) {
      if (c >= longer.poses.size()) continue;
      const TimeNs d = std::abs(longer_t(c) - t);
      if (best == longer.poses.size() || d < best_diff) {
        best = c;
        best_diff = d;
      }
    }
    if (best == longer.poses.size() || best_diff > max_diff_ns) {
      ++a.unmatched;
      continue;
    }
    a.ref_index.push_back(est_longer ? i : best);
    a.est_index.push_back(est_longer ? best : i);
  }
  if (a.ref_index.empty()) {
    auto range = [](const Trajectory& t) {
      return "[" + std::to_string(nsToSeconds(t.poses.front().t_ns)) + ", " + std::to_string(nsToSeconds(t.poses.back().t_ns)) +
             "] s";
    };
    throw std::invalid_argument("no pose pairs within " + std::to_string(options.max_diff_s) + " s: '" + ref.source + "' spans " +
                                range(ref) + ", '" + est.source + "' spans " + range(est) + " (offset " +
                                std::to_string(options.offset_s) + " s)");
  }
  return a;
}

}  // namespace tamar::eval
