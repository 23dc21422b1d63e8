// One scenario run, end to end: simulate, render, feed every selected estimator the very same
// sensor streams, evaluate each against truth and against GPS (the paper's metric), and write
// the run folder (metrics.json, TUM trajectories, plots over the top-down map, report.html).
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace tamar::tools {

struct RunRequest {
  std::string scenario = "halton_quay";     ///< built-in name or a YAML file
  std::vector<std::string> overrides;        ///< "dotted.key=value", applied in order
  std::optional<std::uint64_t> seed;         ///< replaces the scenario's seed
  std::vector<std::string> estimators = {"paper", "essential5pt", "opengv2pt", "deadreckoning"};
  std::filesystem::path out_dir;             ///< created; empty: metrics only, nothing written
  bool plots = true;                         ///< PNG plots and report.html (needs matplotlib)
  bool progress = false;                     ///< a progress line on stderr
  bool log_frames = false;                   ///< write rendered frames into the EuRoC log
  void validate() const;                     ///< throws std::invalid_argument naming the field
};

/// The estimator names `tamar run` accepts (every one runs by default).
std::vector<std::string> knownEstimators();
/// The same, comma-separated (for messages and --help).
std::string knownEstimatorList();

/// Resolves a built-in scenario name or a path.
std::filesystem::path resolveScenario(const std::string& name_or_path);

struct RunOutcome {
  nlohmann::json metrics;                                   ///< what metrics.json holds
  std::map<std::string, std::vector<double>> paper_errors_m;  ///< per estimator: the paper metric's sample errors
};

/// Runs it; returns the metrics (also written to out_dir when given).
RunOutcome runScenario(const RunRequest& request);

}  // namespace tamar::tools
