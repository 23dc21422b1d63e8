// `tamar montecarlo SCENARIO --runs N --out DIR [--seed-base S] [--vary key=lo:hi ...] [--frame-cache DIR] [--resume]`
// N runs seeded from the run index; under `mpirun -np K` the runs are shared across ranks and
// rank 0 merges. runs.csv holds only what is deterministic (no wall-clock timing), so it is
// identical for any K; timing goes to timing.csv. Each finished run is checkpointed at once
// (study_checkpoints.hpp), so a study that stops goes on with --resume.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "atomic_file.hpp"
#include "cli_checks.hpp"
#include "commands.hpp"
#include "estimator_registry.hpp"
#include "frame_cache.hpp"
#include "montecarlo.hpp"
#include "report.hpp"
#include "scenario_runner.hpp"
#include "study_checkpoints.hpp"
#include "tamar/eval/plots.hpp"
#include "tamar/scenes/offscreen_context.hpp"

namespace tamar::tools {
namespace {

struct Vary {
  std::string key;
  double lo, hi;
};

Vary parseVary(const std::string& s) {
  const auto eq = s.find('=');
  const auto colon = s.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || colon == std::string::npos)
    throw std::invalid_argument("--vary expects key=lo:hi, got '" + s + "'");
  Vary v{s.substr(0, eq), 0, 0};
  try {
    v.lo = std::stod(s.substr(eq + 1, colon - eq - 1));
    v.hi = std::stod(s.substr(colon + 1));
  } catch (const std::exception&) {
    throw std::invalid_argument("--vary expects numbers in key=lo:hi, got '" + s + "'");
  }
  if (!(v.hi >= v.lo)) throw std::invalid_argument("--vary needs hi >= lo in '" + s + "'");
  return v;
}

const char* kDeterministicMetrics[][2] = {
    {"truth", "max_m"},  {"truth", "rmse_m"}, {"truth", "final_m"}, {"truth", "final_pct"},
    {"paper_metric", "max_m"},  {"paper_metric", "mean_m"}, {"paper_metric", "rmse_m"},
    {"paper_metric", "affine_scale"},
    {"vision_gain", "final"}, {"vision_gain", "rmse"},
};

/// The world of the run (metrics.json `world`), the same for every estimator of the run.
const char* kWorldMetrics[] = {"sog_ratio", "crab_range_deg", "current_mean_mps", "wind_mean_mps"};

/// The study's figures and report.html (plot failures are named in the report, never fatal).
void writeStudyPage(const std::filesystem::path& out, const nlohmann::json& summary, const std::vector<RunRow>& rows,
                    const std::vector<Vary>& varies, bool keep_runs, const std::string& scenario) {
  StudyReport report;
  report.summary = summary;
  report.runs_kept = keep_runs;
  for (const auto& r : rows) report.rows.push_back(toJson(r));
  for (const auto& v : varies) report.vary_keys.push_back(v.key);
  std::vector<std::string> names;
  // (const: [] on a missing key would be undefined; a study whose runs all failed has none)
  if (summary.contains("estimators"))
    for (const auto& [est, e] : summary["estimators"].items()) names.push_back(est);
  names = orderedEstimators(names);
  const auto cap = eval::probePlotting();
  if (!cap.available) {
    report.plots_note = "plots skipped: " + cap.detail;
  } else {
    try {
      const std::vector<std::string> metrics = {"truth.final_m", "truth.final_pct", "truth.rmse_m", "paper_metric.max_m",
                                                "paper_metric.affine_scale"};
      for (const auto& png : eval::plotStudy(out / "runs.csv", out, names, metrics, report.vary_keys, "truth.final_m",
                                             baselineEstimator()))
        report.figures.push_back({png.stem().string() + " (" + scenario + ")", png.filename().string()});
    } catch (const std::exception& e) {
      spdlog::warn("study plots failed: {}", e.what());
      report.plots_note = std::string("study plots failed: ") + e.what();
    }
    for (const auto& n : names)
      if (std::filesystem::exists(out / ("error_distribution_" + n + ".png")))
        report.figures.push_back({"paper-metric error samples of every run: " + n, "error_distribution_" + n + ".png"});
  }
  writeStudyReport(out, report);
}

struct StudyArgs {
  std::string scenario = "halton_quay";
  int runs = 4;
  std::uint64_t seed_base = 1;
  std::filesystem::path out;
  std::vector<std::string> sets, varies;
  std::string estimators = defaultEstimatorList();
  bool keep_runs = false;
  std::filesystem::path frame_cache;
  bool no_pipeline = false;
  int draw_threads = -1;  ///< -1: RunRequest's default in one process, 0 with several ranks
  bool resume = false;    ///< take the runs OUT/checkpoints holds for this same study
};

void addStudyOptions(CLI::App& sub, StudyArgs& a) {
  sub.add_option("scenario", a.scenario, "Built-in scenario name or YAML file")->capture_default_str();
  sub.add_option("--runs", a.runs, "Number of runs")->check(CLI::Range(1, 100000))->capture_default_str();
  sub.add_option("--out", a.out, "Study folder")->required()->check(nonEmpty());
  sub.add_option("--seed-base", a.seed_base, "Base seed; run i uses runSeed(base, i)")
      ->check(seedNumber())  // before CLI11's own conversion, which would clamp, wrap or read octal
      ->capture_default_str();
  sub.add_option("--set", a.sets, "Override a scenario key for every run: dotted.key=value");
  sub.add_option("--vary", a.varies, "Draw a key uniformly per run: dotted.key=lo:hi (from the run's seed)");
  sub.add_option("--estimators", a.estimators, "Comma-separated estimators")->capture_default_str();
  sub.add_flag("--keep-runs", a.keep_runs, "Keep each run's folder (trajectories, metrics.json)");
  sub.add_option("--frame-cache", a.frame_cache,
                 "Frame cache folder (shared by the ranks): a study varying only estimator options renders once")
      ->check(nonEmpty());
  sub.add_flag("--no-pipeline", a.no_pipeline, "Render in the estimators' thread (the same output, slower)");
  sub.add_option("--draw-threads", a.draw_threads,
                 "Threads drawing frames at once per run, each a copy of the scene (default: 2 in one process, 0 with "
                 "several MPI ranks)")
      ->check(CLI::Range(0, 16));
  sub.add_flag("--resume", a.resume,
               "Take the runs that OUT/checkpoints holds for this same study (binary, scenario, --set, --vary, "
               "estimators, seed base) and compute only the others; runs.csv is that of an uninterrupted study");
}

/// Everything that decides a run's result besides its index (study_checkpoints.hpp). Not the
/// options that leave the results bit-identical: --frame-cache, --no-pipeline, --draw-threads,
/// --keep-runs, the number of runs (--runs 40 --resume extends a study of 20).
nlohmann::json studyIdentity(const StudyArgs& a) {
  nlohmann::json id = {{"binary", executableFingerprint()},
                       {"scenario", a.scenario},
                       {"set", a.sets},
                       {"vary", a.varies},
                       {"estimators", splitEstimatorList(a.estimators)},
                       {"seed_base", a.seed_base}};
  std::error_code ec;
  if (std::filesystem::is_regular_file(a.scenario, ec)) {
    const std::string text = readWholeFile(a.scenario);
    id["scenario_fnv1a64"] = fnv1a64(text.data(), text.size());
  }
  return id;
}

/// --resume: every rank reads every checkpoint of the study (so that all of them stop alike on a
/// checkpoint of another study, before any run) and keeps those of its own runs.
std::map<int, Checkpoint> readCheckpoints(const StudyArgs& a, const nlohmann::json& identity, const std::vector<int>& mine) {
  std::map<int, Checkpoint> kept;
  int loaded = 0, corrupt = 0;
  for (int i = 0; i < a.runs; ++i) {
    Checkpoint c = readCheckpoint(a.out, identity, i, runSeed(a.seed_base, i));
    if (c.state == Checkpoint::State::kOtherStudy)
      throw std::runtime_error("--resume: " + checkpointPath(a.out, i).string() + " was written by another study (it differs in: " +
                               c.detail + "); remove " + (a.out / "checkpoints").string() +
                               " to start again, or use another --out");
    loaded += c.state == Checkpoint::State::kLoaded ? 1 : 0;
    corrupt += c.state == Checkpoint::State::kCorrupt ? 1 : 0;
    if (std::find(mine.begin(), mine.end(), i) != mine.end()) kept.emplace(i, std::move(c));
  }
  spdlog::info("--resume: {} of {} runs taken from {}, {} corrupt checkpoints to compute again", loaded, a.runs,
               (a.out / "checkpoints").string(), corrupt);
  return kept;
}

/// Run i's request: the study's overrides, then its --vary draws (from its seed; kept in `drawn`
/// as applied, runs.csv "vary.<key>").
RunRequest studyRunRequest(const StudyArgs& a, const std::vector<Vary>& varies, const StudyRun& run,
                           std::map<std::string, double>& drawn) {
  RunRequest req;
  req.scenario = a.scenario;
  req.overrides = a.sets;
  std::mt19937_64 rng(run.seed ^ 0xA5A5A5A5A5A5A5A5ULL);
  for (const auto& v : varies) {
    std::uniform_real_distribution<double> u(v.lo, v.hi);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", u(rng));
    req.overrides.push_back(v.key + "=" + buf);
    drawn["vary." + v.key] = std::strtod(buf, nullptr);
  }
  req.seed = run.seed;
  req.estimators = splitEstimatorList(a.estimators);
  char dir[32];
  std::snprintf(dir, sizeof dir, "run_%05d", run.run);
  if (a.keep_runs) req.out_dir = a.out / "runs" / dir;
  req.plots = false;
  req.frame_cache = a.frame_cache;
  req.pipeline = !a.no_pipeline;
  req.draw_threads = a.draw_threads;
  return req;
}

/// One estimator's row of runs.csv from the run's metrics (deterministic figures only).
RunRow studyRow(const StudyRun& run, const std::string& est, const std::map<std::string, double>& drawn,
                const std::string& failure, RunOutcome& outcome) {
  RunRow row;
  row.run = run.run;
  row.seed = run.seed;
  row.estimator = est;
  row.status = failure.empty() ? "ok" : "failed: " + failure;
  row.metrics.insert(drawn.begin(), drawn.end());
  if (!failure.empty()) return row;
  const auto& e = outcome.metrics["estimators"][est];
  row.status = e.value("status", "ok");
  for (const auto& km : kDeterministicMetrics) {
    const auto& v = e.contains(km[0]) ? e[km[0]] : nlohmann::json();
    row.metrics[std::string(km[0]) + "." + km[1]] =
        v.contains(km[1]) && v[km[1]].is_number() ? v[km[1]].get<double>() : std::nan("");
  }
  for (const char* k : kWorldMetrics) {
    const auto& w = outcome.metrics["world"];
    row.metrics[std::string("world.") + k] = w.contains(k) && w[k].is_number() ? w[k].get<double>() : std::nan("");
  }
  return row;
}

/// Runs study run `index` on this rank; a run that fails as a whole is logged and its rows say so.
StudyRun runStudyRun(const StudyArgs& a, const std::vector<Vary>& varies, int index, int rank) {
  StudyRun run;
  run.run = index;
  run.seed = runSeed(a.seed_base, index);
  run.rank = rank;
  std::map<std::string, double> drawn;
  const RunRequest req = studyRunRequest(a, varies, run, drawn);
  const auto t0 = std::chrono::steady_clock::now();
  RunOutcome outcome;
  std::string failure;
  try {
    outcome = runScenario(req);
  } catch (const std::exception& e) {
    failure = e.what();
    spdlog::error("run {} (seed {}) failed: {}", index, run.seed, failure);
  }
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& est : req.estimators) {
    run.rows.push_back(studyRow(run, est, drawn, failure, outcome));
    if (!failure.empty()) continue;
    const auto& ms = outcome.metrics["estimators"][est]["timing"]["median_ms"];
    run.median_ms[est] = ms.is_number() ? ms.get<double>() : std::nan("");
  }
  if (failure.empty()) run.paper_errors_m = outcome.paper_errors_m;
  if (failure.empty() && outcome.metrics.contains("frame_cache"))
    for (const char* k : {"hits", "misses", "corrupt", "stale", "writes", "write_failures", "bytes_written"})
      run.frame_cache[k] = outcome.metrics["frame_cache"][k].get<std::uint64_t>();
  spdlog::info("rank {}: run {} done in {:.1f} s", rank, index, run.wall_s);
  return run;
}

/// runs.csv (deterministic) and timing.csv (wall clock) from every rank's runs, in run order.
std::vector<RunRow> writeRunTables(const std::filesystem::path& out, const std::vector<StudyRun>& all) {
  std::vector<RunRow> rows;
  std::ostringstream timing;
  timing << "run,rank,wall_s,median_ms_per_estimator\n";
  for (const auto& run : all) {
    rows.insert(rows.end(), run.rows.begin(), run.rows.end());
    timing << run.run << "," << run.rank << "," << run.wall_s;
    for (const auto& [est, ms] : run.median_ms) timing << "," << est << "=" << ms;
    timing << "\n";
  }
  {
    std::ofstream f(out / "runs.csv");
    f << formatRunsCsv(rows);
  }
  {
    std::ofstream f(out / "timing.csv");
    f << timing.str();
  }
  return rows;
}

/// summary.json `frame_cache`: the cache over the study (every rank's runs) and its size on disk now.
nlohmann::json studyFrameCache(const std::filesystem::path& dir, const std::vector<StudyRun>& all) {
  nlohmann::json fc = {{"dir", dir.string()}};
  for (const char* k : {"hits", "misses", "corrupt", "stale", "writes", "write_failures", "bytes_written"}) {
    std::uint64_t n = 0;
    for (const auto& run : all)
      if (const auto it = run.frame_cache.find(k); it != run.frame_cache.end()) n += it->second;
    fc[k] = n;
  }
  fc["size_bytes"] = FrameCache::sizeBytes(dir);
  spdlog::info("frame cache {}: {} frames from the cache, {} rendered into it ({} corrupt entries replaced); {:.1f} MB",
               dir.string(), fc["hits"].get<std::uint64_t>(), fc["writes"].get<std::uint64_t>(),
               fc["corrupt"].get<std::uint64_t>(), static_cast<double>(fc["size_bytes"].get<std::uint64_t>()) / 1e6);
  return fc;
}

/// Runs that failed as a whole (the scenario did not run): counted, listed, and the exit code.
nlohmann::json failedRuns(const std::vector<StudyRun>& all) {
  nlohmann::json failed = nlohmann::json::array();
  for (const auto& run : all)
    for (const auto& row : run.rows)
      if (row.status.rfind("failed: ", 0) == 0) {
        failed.push_back({{"run", run.run}, {"seed", run.seed}, {"reason", row.status.substr(8)}});
        break;
      }
  return failed;
}

/// summary.json: the metrics' distributions, the ranks' timing and load, the cache, the failures.
nlohmann::json studySummary(const StudyArgs& a, const std::vector<StudyRun>& all, const std::vector<RunRow>& rows,
                            double wall, int ranks) {
  double run_wall_sum = 0.0;
  for (const auto& run : all) run_wall_sum += run.wall_s;
  auto summary = summarise(rows, {"truth.final_m", "truth.rmse_m", "paper_metric.max_m"});
  summary["scenario"] = a.scenario;
  summary["seed_base"] = a.seed_base;
  summary["ranks"] = ranks;
  summary["wall_s"] = wall;
  summary["run_wall_sum_s"] = run_wall_sum;
  // How busy the ranks were (1 = none waited). Not the speed-up: runs sharing a machine's cores
  // slow each other down, which only a single-process run of the same study shows
  // (tools/bench-mpi).
  summary["load_balance"] = run_wall_sum / (wall * ranks);
  const nlohmann::json failed_runs = failedRuns(all);
  if (!a.frame_cache.empty()) summary["frame_cache"] = studyFrameCache(a.frame_cache, all);
  int resumed = 0, corrupt = 0, unsaved = 0;
  for (const auto& run : all) {
    resumed += run.checkpoint == "resumed" ? 1 : 0;
    corrupt += run.checkpoint == "corrupt" ? 1 : 0;
    unsaved += run.checkpoint == "write_failed" ? 1 : 0;
  }
  summary["checkpoints"] = {{"dir", (a.out / "checkpoints").string()}, {"resume", a.resume}, {"runs_resumed", resumed},
                            {"corrupt_recomputed", corrupt}, {"write_failures", unsaved}};
  summary["runs_ok"] = a.runs - static_cast<int>(failed_runs.size());
  summary["runs_failed"] = failed_runs.size();
  summary["failed_runs"] = failed_runs;
  return summary;
}

/// The paper's Fig. 11 analogue per estimator: the error distribution over all runs.
void plotErrorDistributions(const StudyArgs& a, const std::vector<StudyRun>& all) {
  std::map<std::string, std::vector<std::vector<double>>> errors;  // per estimator, in run order
  for (const auto& run : all)
    for (const auto& [est, e] : run.paper_errors_m) errors[est].push_back(e);
  const auto cap = eval::probePlotting();
  if (!cap.available) {
    spdlog::warn("plots skipped: {}", cap.detail);
    return;
  }
  try {
    for (const auto& [est, errs] : errors) {
      const auto csv = a.out / ("errors_" + est + ".csv");
      eval::writeErrorDistributionCsv(errs, csv);
      eval::plotErrorDistribution(csv, a.out / ("error_distribution_" + est + ".png"),
                                  a.scenario + ": paper-metric error over " + std::to_string(errs.size()) + " runs (" +
                                      est + ")");
    }
  } catch (const std::exception& e) {
    spdlog::warn("Monte-Carlo plots failed: {}", e.what());
  }
}

/// The terminal summary: per estimator the medians, the best share and how often it beats the baseline.
void printStudy(const StudyArgs& a, nlohmann::json summary, double wall, int ranks) {  // a copy: [] may insert
  const double run_wall_sum = summary["run_wall_sum_s"].get<double>();
  std::printf("%d runs on %d rank(s): wall %.1f s, sum of run times %.1f s, load balance %.0f %%\n", a.runs, ranks,
              wall, run_wall_sum, 100.0 * run_wall_sum / (wall * ranks));
  std::printf("  %-14s %22s %21s %27s %22s %24s\n", "estimator", "median final error [m]", "median final [% dist]",
              "median paper_metric.max [m]", "best final error [%]", ("beats " + baselineEstimator() + " [%]").c_str());
  const std::string beats_key = "beats_" + baselineEstimator() + "_share";
  const nlohmann::json beats = summary.contains(beats_key) ? summary[beats_key] : nlohmann::json();
  for (const auto& est : orderedEstimators(summary["estimators"])) {
    const auto& mm = summary["estimators"][est]["metrics"];
    auto med = [&](const char* k) { return mm.contains(k) ? formatNumber(mm[k]["median"]) : std::string("-"); };
    const bool has_beat = beats.contains("truth.final_m") && beats["truth.final_m"].contains(est);
    std::printf("  %-14s %22s %21s %27s %22.0f %24s\n", est.c_str(), med("truth.final_m").c_str(),
                med("truth.final_pct").c_str(), med("paper_metric.max_m").c_str(),
                100.0 * summary["best_share"]["truth.final_m"].value(est, 0.0),
                has_beat ? formatNumber(100.0 * beats["truth.final_m"][est].get<double>()).c_str() : "-");
  }
  std::printf("wrote %s and %s\n", (a.out / "runs.csv").string().c_str(), (a.out / "report.html").string().c_str());
}

/// Rank 0: every output of the study from every rank's runs; the exit code (3: some runs failed).
int writeStudy(const StudyArgs& a, const std::vector<Vary>& varies, const std::vector<StudyRun>& all, double wall,
               int ranks) {
  std::filesystem::create_directories(a.out);
  const std::vector<RunRow> rows = writeRunTables(a.out, all);
  const nlohmann::json summary = studySummary(a, all, rows, wall, ranks);
  {
    std::ofstream f(a.out / "summary.json");
    f << summary.dump(2) << "\n";
  }
  plotErrorDistributions(a, all);
  writeStudyPage(a.out, summary, rows, varies, a.keep_runs, a.scenario);
  printStudy(a, summary, wall, ranks);
  const auto& failed_runs = summary["failed_runs"];
  if (!failed_runs.empty()) {
    spdlog::error("{} of {} runs failed (summary.json \"failed_runs\"); first: run {}: {}", failed_runs.size(), a.runs,
                  failed_runs[0]["run"].get<int>(), failed_runs[0]["reason"].get<std::string>());
    return 3;
  }
  return 0;
}

/// This rank's runs: each taken from its checkpoint (--resume) or computed and checkpointed.
std::vector<StudyRun> runRanksRuns(const StudyArgs& a, const std::vector<Vary>& varies, const MpiWorld& world) {
  const nlohmann::json identity = studyIdentity(a);
  const std::vector<int> indices = runsForRank(a.runs, world.rank(), world.size());
  std::map<int, Checkpoint> saved;
  if (a.resume) {
    saved = readCheckpoints(a, identity, indices);
  } else if (world.rank() == 0) {
    std::error_code ec;
    int found = 0;
    for (std::filesystem::directory_iterator it(a.out / "checkpoints", ec), end; !ec && it != end; it.increment(ec))
      found += it->path().extension() == ".json" ? 1 : 0;
    if (found > 0)
      spdlog::warn("{} holds {} checkpoint(s) of an earlier study; without --resume they are replaced as the runs finish",
                   (a.out / "checkpoints").string(), found);
  }
  std::vector<StudyRun> mine;
  for (int i : indices) {
    const auto it = saved.find(i);
    if (it != saved.end() && it->second.state == Checkpoint::State::kLoaded) {
      mine.push_back(std::move(it->second.run));
      mine.back().checkpoint = "resumed";
      continue;
    }
    const bool corrupt = it != saved.end() && it->second.state == Checkpoint::State::kCorrupt;
    if (corrupt) spdlog::warn("--resume: the checkpoint of run {} is corrupt ({}): computing it again", i, it->second.detail);
    StudyRun run = runStudyRun(a, varies, i, world.rank());
    std::string why;
    const bool saved_ok = writeCheckpoint(a.out, identity, run, &why);
    if (!saved_ok) spdlog::warn("run {}: its checkpoint was not saved ({}); a --resume would compute it again", i, why);
    run.checkpoint = !saved_ok ? "write_failed" : (corrupt ? "corrupt" : "");
    mine.push_back(std::move(run));
  }
  return mine;
}

int runStudy(const StudyArgs& args) {
  StudyArgs a = args;
  std::vector<Vary> varies;
  for (const auto& v : a.varies) varies.push_back(parseVary(v));
  if (!a.frame_cache.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(a.frame_cache, ec);
    if (ec || !std::filesystem::is_directory(a.frame_cache))
      throw std::runtime_error("--frame-cache: cannot create the folder " + a.frame_cache.string() +
                               (ec ? ": " + ec.message() : std::string()));
  }
  int argc = 0;
  char** argv = nullptr;
  MpiWorld world(&argc, &argv);
  // Mesa's llvmpipe renders with a thread per core (and one more: main()), so one run already
  // keeps about 1.45 of 2 cores busy; K ranks would then fight over the cores. With several
  // ranks each renders on one thread (same pixels: the output is identical), unless the user
  // set it.
  if (world.size() > 1) scenes::configureRasteriserThreads(1);  // unless the user set LP_NUM_THREADS
  // Likewise one run's pipelined renderer (docs/user-guide.md "Speed") fills 2 cores by itself:
  // with several ranks each draws in its render thread, one scene a rank (measured on 2 cores:
  // 135.6 s against 138.3 s with two draw threads, and a scene's memory less per rank).
  if (a.draw_threads < 0) a.draw_threads = world.size() > 1 ? 0 : RunRequest{}.draw_threads;
  const auto wall0 = std::chrono::steady_clock::now();
  const std::vector<StudyRun> mine = runRanksRuns(a, varies, world);
  const std::vector<StudyRun> all = world.gather(mine);  // sorted by run index on rank 0
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (world.rank() != 0) return 0;
  return writeStudy(a, varies, all, wall, world.size());
}

}  // namespace

Command monteCarloCommand() {
  auto a = std::make_shared<StudyArgs>();
  Command c;
  c.add = [=](CLI::App& app) {
    auto* sub = app.add_subcommand("montecarlo", "Monte-Carlo study: N seeded runs, shared across MPI ranks");
    addStudyOptions(*sub, *a);
    return sub;
  };
  c.run = [=]() { return runStudy(*a); };
  return c;
}

}  // namespace tamar::tools
