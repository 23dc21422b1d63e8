// `tamar montecarlo SCENARIO --runs N --out DIR [--seed-base S] [--vary key=lo:hi ...] [--frame-cache DIR]`
// N runs seeded from the run index; under `mpirun -np K` the runs are shared across ranks and
// rank 0 merges. runs.csv holds only what is deterministic (no wall-clock timing), so it is
// identical for any K; timing goes to timing.csv.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "frame_cache.hpp"
#include "montecarlo.hpp"
#include "report.hpp"
#include "scenario_runner.hpp"
#include "tamar/eval/plots.hpp"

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
                                             kBaselineEstimator))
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

}  // namespace

Command monteCarloCommand() {
  struct Args {
    std::string scenario = "halton_quay";
    int runs = 4;
    std::uint64_t seed_base = 1;
    std::filesystem::path out;
    std::vector<std::string> sets, varies;
    std::string estimators = "tamar,paper,essential5pt,opengv2pt,deadreckoning";
    bool keep_runs = false;
    std::filesystem::path frame_cache;
    bool no_pipeline = false;
  };
  auto a = std::make_shared<Args>();
  Command c;
  c.add = [=](CLI::App& app) {
    auto* sub = app.add_subcommand("montecarlo", "Monte-Carlo study: N seeded runs, shared across MPI ranks");
    sub->add_option("scenario", a->scenario, "Built-in scenario name or YAML file")->capture_default_str();
    sub->add_option("--runs", a->runs, "Number of runs")->check(CLI::Range(1, 100000))->capture_default_str();
    sub->add_option("--out", a->out, "Study folder")->required()->check(nonEmpty());
    sub->add_option("--seed-base", a->seed_base, "Base seed; run i uses runSeed(base, i)")->capture_default_str();
    sub->add_option("--set", a->sets, "Override a scenario key for every run: dotted.key=value");
    sub->add_option("--vary", a->varies, "Draw a key uniformly per run: dotted.key=lo:hi (from the run's seed)");
    sub->add_option("--estimators", a->estimators, "Comma-separated estimators")->capture_default_str();
    sub->add_flag("--keep-runs", a->keep_runs, "Keep each run's folder (trajectories, metrics.json)");
    sub->add_option("--frame-cache", a->frame_cache,
                    "Frame cache folder (shared by the ranks): a study varying only estimator options renders once")
        ->check(nonEmpty());
    sub->add_flag("--no-pipeline", a->no_pipeline, "Render in the estimators' thread (the same output, slower)");
    return sub;
  };
  c.run = [=]() {
    std::vector<Vary> varies;
    for (const auto& v : a->varies) varies.push_back(parseVary(v));
    if (!a->frame_cache.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(a->frame_cache, ec);
      if (ec || !std::filesystem::is_directory(a->frame_cache))
        throw std::runtime_error("--frame-cache: cannot create the folder " + a->frame_cache.string() +
                                 (ec ? ": " + ec.message() : std::string()));
    }
    int argc = 0;
    char** argv = nullptr;
    MpiWorld world(&argc, &argv);
    // Mesa's llvmpipe renders with one thread per core, so one run already keeps about 1.45 of
    // 2 cores busy; K ranks would then fight over the cores. With several ranks each renders on
    // one thread (same pixels: the output is identical), unless the user set it.
    if (world.size() > 1) ::setenv("LP_NUM_THREADS", "1", /*overwrite=*/0);
    const auto wall0 = std::chrono::steady_clock::now();
    std::vector<StudyRun> mine;
    for (int i : runsForRank(a->runs, world.rank(), world.size())) {
      StudyRun run;
      run.run = i;
      run.seed = runSeed(a->seed_base, i);
      run.rank = world.rank();
      RunRequest req;
      req.scenario = a->scenario;
      req.overrides = a->sets;
      std::mt19937_64 rng(run.seed ^ 0xA5A5A5A5A5A5A5A5ULL);
      std::map<std::string, double> drawn;  // the run's --vary values, as applied (runs.csv "vary.<key>")
      for (const auto& v : varies) {
        std::uniform_real_distribution<double> u(v.lo, v.hi);
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.6g", u(rng));
        req.overrides.push_back(v.key + "=" + buf);
        drawn["vary." + v.key] = std::strtod(buf, nullptr);
      }
      req.seed = run.seed;
      req.estimators.clear();
      for (std::size_t p = 0; p != std::string::npos;) {
        const auto q = a->estimators.find(',', p);
        const auto item = a->estimators.substr(p, q == std::string::npos ? q : q - p);
        if (!item.empty()) req.estimators.push_back(item);
        p = q == std::string::npos ? q : q + 1;
      }
      char dir[32];
      std::snprintf(dir, sizeof dir, "run_%05d", i);
      if (a->keep_runs) req.out_dir = a->out / "runs" / dir;
      req.plots = false;
      req.frame_cache = a->frame_cache;
      req.pipeline = !a->no_pipeline;
      const auto t0 = std::chrono::steady_clock::now();
      RunOutcome outcome;
      std::string failure;
      try {
        outcome = runScenario(req);
      } catch (const std::exception& e) {
        failure = e.what();
        spdlog::error("run {} (seed {}) failed: {}", i, run.seed, failure);
      }
      run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      for (const auto& est : req.estimators) {
        RunRow row;
        row.run = i;
        row.seed = run.seed;
        row.estimator = est;
        row.status = failure.empty() ? "ok" : "failed: " + failure;
        row.metrics.insert(drawn.begin(), drawn.end());
        if (failure.empty()) {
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
          const auto& ms = e["timing"]["median_ms"];
          run.median_ms[est] = ms.is_number() ? ms.get<double>() : std::nan("");
        }
        run.rows.push_back(row);
      }
      if (failure.empty()) run.paper_errors_m = outcome.paper_errors_m;
      if (failure.empty() && outcome.metrics.contains("frame_cache"))
        for (const char* k : {"hits", "misses", "corrupt", "stale", "writes", "write_failures", "bytes_written"})
          run.frame_cache[k] = outcome.metrics["frame_cache"][k].get<std::uint64_t>();
      spdlog::info("rank {}: run {} done in {:.1f} s", world.rank(), i, run.wall_s);
      mine.push_back(std::move(run));
    }

    const std::vector<StudyRun> all = world.gather(mine);  // sorted by run index on rank 0
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (world.rank() != 0) return 0;

    std::filesystem::create_directories(a->out);
    std::vector<RunRow> rows;
    std::map<std::string, std::vector<std::vector<double>>> errors;  // per estimator, in run order
    std::ostringstream timing;
    timing << "run,rank,wall_s,median_ms_per_estimator\n";
    double run_wall_sum = 0.0;
    for (const auto& run : all) {
      rows.insert(rows.end(), run.rows.begin(), run.rows.end());
      for (const auto& [est, e] : run.paper_errors_m) errors[est].push_back(e);
      run_wall_sum += run.wall_s;
      timing << run.run << "," << run.rank << "," << run.wall_s;
      for (const auto& [est, ms] : run.median_ms) timing << "," << est << "=" << ms;
      timing << "\n";
    }
    {
      std::ofstream f(a->out / "runs.csv");
      f << formatRunsCsv(rows);
    }
    {
      std::ofstream f(a->out / "timing.csv");
      f << timing.str();
    }
    auto summary = summarise(rows, {"truth.final_m", "truth.rmse_m", "paper_metric.max_m"});
    summary["scenario"] = a->scenario;
    summary["seed_base"] = a->seed_base;
    summary["ranks"] = world.size();
    summary["wall_s"] = wall;
    summary["run_wall_sum_s"] = run_wall_sum;
    // How busy the ranks were (1 = none waited). Not the speed-up: runs sharing a machine's cores
    // slow each other down, which only a single-process run of the same study shows
    // (tools/bench-mpi).
    summary["load_balance"] = run_wall_sum / (wall * world.size());
    // Runs that failed as a whole (the scenario did not run): counted, listed, and the exit code.
    nlohmann::json failed_runs = nlohmann::json::array();
    for (const auto& run : all)
      for (const auto& row : run.rows)
        if (row.status.rfind("failed: ", 0) == 0) {
          failed_runs.push_back({{"run", run.run}, {"seed", run.seed}, {"reason", row.status.substr(8)}});
          break;
        }
    if (!a->frame_cache.empty()) {
      // The cache over the study (every rank's runs) and its size on disk now.
      nlohmann::json fc = {{"dir", a->frame_cache.string()}};
      for (const char* k : {"hits", "misses", "corrupt", "stale", "writes", "write_failures", "bytes_written"}) {
        std::uint64_t n = 0;
        for (const auto& run : all)
          if (const auto it = run.frame_cache.find(k); it != run.frame_cache.end()) n += it->second;
        fc[k] = n;
      }
      fc["size_bytes"] = FrameCache::sizeBytes(a->frame_cache);
      summary["frame_cache"] = fc;
      spdlog::info("frame cache {}: {} frames from the cache, {} rendered into it ({} corrupt entries replaced); {:.1f} MB",
                   a->frame_cache.string(), fc["hits"].get<std::uint64_t>(), fc["writes"].get<std::uint64_t>(),
                   fc["corrupt"].get<std::uint64_t>(), static_cast<double>(fc["size_bytes"].get<std::uint64_t>()) / 1e6);
    }
    summary["runs_ok"] = a->runs - static_cast<int>(failed_runs.size());
    summary["runs_failed"] = failed_runs.size();
    summary["failed_runs"] = failed_runs;
    {
      std::ofstream f(a->out / "summary.json");
      f << summary.dump(2) << "\n";
    }
    // Plots: the paper's Fig. 11 analogue (error distribution over all runs) per estimator, and
    // the estimators side by side.
    const auto cap = eval::probePlotting();
    if (cap.available) {
      try {
        for (const auto& [est, errs] : errors) {
          const auto csv = a->out / ("errors_" + est + ".csv");
          eval::writeErrorDistributionCsv(errs, csv);
          eval::plotErrorDistribution(csv, a->out / ("error_distribution_" + est + ".png"),
                                      a->scenario + ": paper-metric error over " + std::to_string(errs.size()) +
                                          " runs (" + est + ")");
        }
      } catch (const std::exception& e) {
        spdlog::warn("Monte-Carlo plots failed: {}", e.what());
      }
    } else {
      spdlog::warn("plots skipped: {}", cap.detail);
    }
    writeStudyPage(a->out, summary, rows, varies, a->keep_runs, a->scenario);
    std::printf("%d runs on %d rank(s): wall %.1f s, sum of run times %.1f s, load balance %.0f %%\n",
                a->runs, world.size(), wall, run_wall_sum, 100.0 * run_wall_sum / (wall * world.size()));
    std::printf("  %-14s %22s %21s %27s %22s %24s\n", "estimator", "median final error [m]", "median final [% dist]",
                "median paper_metric.max [m]", "best final error [%]", "beats deadreckoning [%]");
    const auto& beats = summary.contains("beats_deadreckoning_share") ? summary["beats_deadreckoning_share"] : nlohmann::json();
    for (const auto& est : orderedEstimators(summary["estimators"])) {
      const auto& mm = summary["estimators"][est]["metrics"];
      auto med = [&](const char* k) { return mm.contains(k) ? formatNumber(mm[k]["median"]) : std::string("-"); };
      const bool has_beat = beats.contains("truth.final_m") && beats["truth.final_m"].contains(est);
      std::printf("  %-14s %22s %21s %27s %22.0f %24s\n", est.c_str(), med("truth.final_m").c_str(),
                  med("truth.final_pct").c_str(), med("paper_metric.max_m").c_str(),
                  100.0 * summary["best_share"]["truth.final_m"].value(est, 0.0),
                  has_beat ? formatNumber(100.0 * beats["truth.final_m"][est].get<double>()).c_str() : "-");
    }
    std::printf("wrote %s and %s\n", (a->out / "runs.csv").string().c_str(), (a->out / "report.html").string().c_str());
    if (!failed_runs.empty()) {
      spdlog::error("{} of {} runs failed (summary.json \"failed_runs\"); first: run {}: {}", failed_runs.size(), a->runs,
                    failed_runs[0]["run"].get<int>(), failed_runs[0]["reason"].get<std::string>());
      return 3;
    }
    return 0;
  };
  return c;
}

}  // namespace tamar::tools
