// Checkpoints of a Monte-Carlo study: each run, once finished, is saved at once as
// OUT/checkpoints/run_<index>.json, so that a study that stops part-way (a crash, a killed job, a
// lost node) goes on with `tamar montecarlo ... --resume`, computing only the runs it lacks, and
// writes the same runs.csv as an uninterrupted study. A checkpoint carries the study's identity:
// everything that decides a run's result besides its index (the binary, the scenario and its
// overrides, the --vary draws, the estimators, the base seed). A checkpoint of another study is
// an error, never a silent mix; a truncated or corrupt one is logged, counted and run again.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "montecarlo.hpp"

namespace tamar::tools {

/// OUT/checkpoints/run_<index>.json.
std::filesystem::path checkpointPath(const std::filesystem::path& study_out, int run);

/// 64-bit FNV-1a of this process's executable (/proc/self/exe), as 16 hex digits: a rebuilt
/// binary is another study. Empty when it cannot be read.
std::string executableFingerprint();

/// Saves `run` with the study's identity, atomically. False with `why` on failure (the caller
/// logs it: the run's result is still in memory and in runs.csv).
bool writeCheckpoint(const std::filesystem::path& study_out, const nlohmann::json& identity, const StudyRun& run,
                     std::string* why);

struct Checkpoint {
  enum class State {
    kMissing,     ///< no file: the run is to be computed
    kLoaded,      ///< `run` holds the saved run
    kCorrupt,     ///< unreadable, not a checkpoint, or of another run index or seed: run again
    kOtherStudy,  ///< written by a study with another identity: `detail` names what differs
  };
  State state = State::kMissing;
  StudyRun run;
  std::string detail;  ///< why it is corrupt, or which identity fields differ
};

/// Reads run `run`'s checkpoint (seed `seed`) and checks it against `identity`.
Checkpoint readCheckpoint(const std::filesystem::path& study_out, const nlohmann::json& identity, int run,
                          std::uint64_t seed);

/// The top-level identity fields whose values differ, comma-separated ("" when equal).
std::string identityDifference(const nlohmann::json& have, const nlohmann::json& want);

}  // namespace tamar::tools
