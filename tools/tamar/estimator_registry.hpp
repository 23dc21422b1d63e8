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

namespace tamar::tools {

struct EstimatorEntry {
  std::string name;             ///< as on the command line, in metrics.json and as NAME.tum
  std::string description;      ///< one line, for --help and docs
  std::string options_section;  ///< the `estimator:` key its options are read from
  std::function<std::unique_ptr<Odometry>(const EstimatorConfig&)> make;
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
/// known ones when `name` is unknown.
std::unique_ptr<Odometry> makeEstimator(const std::string& name, const EstimatorConfig& config);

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
