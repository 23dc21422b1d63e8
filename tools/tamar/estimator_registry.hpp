// The one list of estimators the commands know (tamar run, montecarlo, hil, replay, and the
// reports' order): per estimator its name, a one-line description, its factory, the section of
// the scenario's `estimator:` block its options come from (estimator_config.hpp loads them),
// whether `run` and `montecarlo` run it by default, and whether it is the baseline. The table's
// order is the display order: ours first, the peers, the baseline last.
//
// Adding an estimator: one entry in estimatorRegistry() (estimator_registry.cpp), plus its
// options in EstimatorConfig when it has its own section.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "estimator_config.hpp"
#include "tamar/estimator/odometry.hpp"
#include "tamar/peers/frame_tracks.hpp"

namespace tamar::tools {

/// Track once, estimate many (issue 15): the estimators of one run whose tracks would be the same
/// (an equal peers::FrameTracksKey: camera, tracker options, water mask, front end) get one
/// FrameTracks. Their outputs are bit-identical to tracking apart; only the time is saved.
class TrackSharing {
 public:
  /// The FrameTracks for `key`, made on first use; `estimator` is recorded in its group.
  std::shared_ptr<peers::FrameTracks> tracksFor(const peers::FrameTracksKey& key, const std::string& estimator);
  /// The groups of two or more estimators that share one FrameTracks, in order of creation.
  std::vector<std::vector<std::string>> sharedGroups() const;

 private:
  struct Group {
    peers::FrameTracksKey key;
    std::shared_ptr<peers::FrameTracks> tracks;
    std::vector<std::string> estimators;
  };
  std::vector<Group> groups_;
};

struct EstimatorEntry {
  std::string name;             ///< as on the command line, in metrics.json and as NAME.tum
  std::string description;      ///< one line, for --help and docs
  std::string options_section;  ///< the `estimator:` key its options are read from
  /// `sharing`: tracks shared with the run's other estimators, or nullptr (each tracks alone).
  std::function<std::unique_ptr<Odometry>(const EstimatorConfig&, TrackSharing* sharing)> make;
  bool runs_by_default = true;  ///< in `tamar run` / `montecarlo` without --estimators
  bool baseline = false;        ///< drawn dashed, listed last, the reference of vision_gain
};

/// Every estimator, in display order.
const std::vector<EstimatorEntry>& estimatorRegistry();

/// The entry of `name`, or nullptr.
const EstimatorEntry* findEstimator(const std::string& name);

/// The names run without --estimators, in display order.
std::vector<std::string> defaultEstimators();
/// The same, joined by `separator` (the --estimators default).
std::string defaultEstimatorList(const std::string& separator = ",");
/// Every registered name, in display order.
std::vector<std::string> knownEstimators();
/// The same, joined by `separator` (for messages and --help).
std::string knownEstimatorList(const std::string& separator = ", ");

/// A fresh estimator by name with the run's options; throws std::invalid_argument naming the
/// known ones when `name` is unknown. With `sharing`, it tracks with the run's other estimators
/// whose tracks are the same.
std::unique_ptr<Odometry> makeEstimator(const std::string& name, const EstimatorConfig& config,
                                        TrackSharing* sharing = nullptr);

/// Throws std::invalid_argument ("`what`: unknown estimator 'x' (known: ...)") unless registered.
void requireKnownEstimator(const std::string& name, const std::string& what);

/// "a,b,,c" -> {"a", "b", "c"} (empty items skipped; names are not checked here).
std::vector<std::string> splitEstimatorList(const std::string& comma_separated);

/// Position in the display order: the registry's index for a registered name, 100 for any other
/// (callers sort those alphabetically), 1000 for the baseline.
int displayRank(const std::string& name);

/// The baseline's name ("deadreckoning").
const std::string& baselineEstimator();

}  // namespace tamar::tools
