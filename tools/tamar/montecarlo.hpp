// Monte-Carlo studies: N runs, each seeded from its run index (never from the worker), shared
// across MPI ranks (or run in one process), merged by rank 0 into runs.csv and summary.json.
// Results do not depend on the number of ranks: the merge sorts by run index, and every run's
// inputs depend only on (seed_base, run index).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace tamar::tools {

/// One row of runs.csv: one run of one estimator.
struct RunRow {
  int run = 0;                        ///< run index in [0, N)
  std::uint64_t seed = 0;             ///< the run's seed, from runSeed(seed_base, run)
  std::string estimator;              ///< a registered name (estimator_registry.hpp)
  std::string status;                 ///< "ok" or the reason the run failed
  std::map<std::string, double> metrics;  ///< "truth.final_m" -> value; NaN where not computed
};

/// Everything one Monte-Carlo run sends to rank 0.
struct StudyRun {
  int run = 0;
  std::uint64_t seed = 0;
  int rank = 0;                       ///< who computed it (timing.csv only)
  double wall_s = 0.0;                ///< wall time of the run (timing.csv only: not deterministic)
  std::vector<RunRow> rows;           ///< one per estimator
  std::map<std::string, std::vector<double>> paper_errors_m;  ///< per estimator: the paper metric's samples
  std::map<std::string, double> median_ms;                    ///< per estimator, per frame (timing.csv only)
  std::map<std::string, std::uint64_t> frame_cache;           ///< the run's frame cache counters (empty: no cache)
  /// --resume (study_checkpoints.hpp): "resumed" (taken from its checkpoint), "corrupt" (its
  /// checkpoint was unreadable: computed again); "write_failed" when its checkpoint could not be
  /// saved; empty otherwise.
  std::string checkpoint;
};

/// The seed of run `run_index`: SplitMix64 of (seed_base, index), so neighbouring runs are
/// decorrelated and the value never depends on which worker computes it.
std::uint64_t runSeed(std::uint64_t seed_base, int run_index);

/// The runs rank `rank` of `size` computes: run i goes to rank i % size.
std::vector<int> runsForRank(int runs, int rank, int size);

/// runs.csv text: header `run,seed,estimator,status,<metrics sorted by name>`; rows sorted by
/// (run, estimator); numbers printed with %.9g; "nan" where a metric is missing.
std::string formatRunsCsv(std::vector<RunRow> rows);

/// Per estimator and metric: n, mean, median, p90 (finite values only); and for each metric in
/// `ranking_metrics` the share of runs in which each estimator had the lowest value.
nlohmann::json summarise(const std::vector<RunRow>& rows, const std::vector<std::string>& ranking_metrics);

/// An MPI world for the lifetime of the object: rank 0 of 1 when not launched by mpirun.
class MpiWorld {
 public:
  MpiWorld(int* argc, char*** argv);
  ~MpiWorld();
  MpiWorld(const MpiWorld&) = delete;
  MpiWorld& operator=(const MpiWorld&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  /// Gathers every rank's text on rank 0, in rank order (others get an empty vector).
  std::vector<std::string> gatherText(const std::string& mine) const;
  /// Gathers every rank's rows on rank 0 (others get an empty vector).
  std::vector<RunRow> gather(const std::vector<RunRow>& mine) const;
  /// Gathers every rank's runs on rank 0, sorted by run index (others get an empty vector).
  std::vector<StudyRun> gather(const std::vector<StudyRun>& mine) const;
  void barrier() const;

 private:
  int rank_ = 0;
  int size_ = 1;
  bool initialised_here_ = false;
};

nlohmann::json toJson(const RunRow& row);
RunRow runRowFromJson(const nlohmann::json& j);
nlohmann::json toJson(const StudyRun& run);
StudyRun studyRunFromJson(const nlohmann::json& j);

}  // namespace tamar::tools
