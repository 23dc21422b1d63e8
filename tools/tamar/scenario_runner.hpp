// One scenario run, end to end: simulate, render, feed every selected estimator the very same
// sensor streams, evaluate each against truth and against GPS (the paper's metric), and write
// the run folder (metrics.json, TUM trajectories, plots over the top-down map, report.html).
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "estimator_config.hpp"
#include "estimator_registry.hpp"
#include "tamar/estimator/odometry.hpp"

namespace tamar::tools {

struct RunRequest {
  std::string scenario = "halton_quay";     ///< built-in name or a YAML file
  std::vector<std::string> overrides;        ///< "dotted.key=value", applied in order
  std::optional<std::uint64_t> seed;         ///< replaces the scenario's seed
  std::vector<std::string> estimators = defaultEstimators();  ///< registered names (estimator_registry.hpp)
  std::filesystem::path out_dir;             ///< created; empty: metrics only, nothing written
  std::filesystem::path out_root;            ///< out_dir empty and this set: defaultRunDir(out_root, ...)
  bool plots = true;                         ///< PNG plots and report.html (needs matplotlib)
  bool progress = false;                     ///< a progress line on stderr
  bool log_frames = false;                   ///< write rendered frames into the EuRoC log
  bool pipeline = true;                      ///< render ahead in a thread of its own (false: the serial order)
  std::size_t render_ahead = 8;              ///< frames the renderer may be ahead of the estimators
  int draw_threads = 2;                      ///< pipelined: threads drawing frames at once, each with its own scene (0..16)
  std::filesystem::path frame_cache;         ///< a frame cache folder (empty: none), docs/user-guide.md
  bool share_tracks = true;                  ///< estimators with the same tracks track once (the same output)
  void validate() const;                     ///< throws std::invalid_argument naming the field
};

/// `runs/<scenario>-s<seed>-<n>` under `root` with the smallest n >= 1 not yet taken: where
/// `tamar run` writes without --out.
std::filesystem::path defaultRunDir(const std::filesystem::path& root, const std::string& scenario, std::uint64_t seed);

struct RunOutcome {
  nlohmann::json metrics;                                   ///< what metrics.json holds
  std::filesystem::path out_dir;                            ///< where the run folder went (empty: none)
  std::map<std::string, std::vector<double>> paper_errors_m;  ///< per estimator: the paper metric's sample errors
};

/// Runs it; returns the metrics (also written to out_dir when given).
RunOutcome runScenario(const RunRequest& request);

}  // namespace tamar::tools
