// `tamar run [SCENARIO] [--out DIR] [--seed N] [--estimators LIST] [--set key=value ...]
//            [--frame-cache DIR] [--no-pipeline]`
#include <cmath>
#include <cstdio>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "estimator_registry.hpp"
#include "report.hpp"
#include "scenario_runner.hpp"

namespace tamar::tools {
namespace {

std::string cell(const nlohmann::json& j, int width, const char* fmt = "%.2f") {
  std::string v = formatNumber(j, fmt);
  if (static_cast<int>(v.size()) < width) v.insert(0, static_cast<std::size_t>(width) - v.size(), ' ');
  return v;
}

double statusShare(const nlohmann::json& e, const char* status) {
  double total = 0, n = 0;
  for (const auto& [k, v] : jsonAt(e, {"statuses"}).items()) {
    if (!v.is_number()) continue;
    total += v.get<double>();
    if (k == status) n += v.get<double>();
  }
  return total > 0 ? 100.0 * n / total : 0.0;
}

}  // namespace

void printRunSummary(const nlohmann::json& m) {
  std::printf("scenario %s  seed %s  frames %s  distance %.1f m  outage %.1f m  wall %.1f s  real-time x%.2f\n",
              m["scenario"].get<std::string>().c_str(), m["seed"].dump().c_str(), m["frames"].dump().c_str(),
              m["distance_m"].get<double>(), m["outage"]["distance_m"].get<double>(), m["wall_s"].get<double>(),
              m["realtime_factor"].get<double>());
  std::printf("against truth during the outage, unaligned; paper_metric = the paper's affine-aligned metric "
              "(floor %s m: truth vs GPS)\n",
              formatNumber(jsonAt(m, {"paper_floor", "max_m"})).c_str());
  std::printf("%-14s %-9s %15s %14s %13s %20s %12s %13s %12s\n", "estimator", "health", "final error [m]",
              "final [% dist]", "RMSE [m]", "paper_metric.max [m]", "affine scale", "degr+lost [%]", "ms/frame");
  for (const auto& name : orderedEstimators(m["estimators"])) {
    const auto& e = m["estimators"][name];
    const double bad = statusShare(e, "degraded") + statusShare(e, "lost");
    std::printf("%-14s %-9s %15s %14s %13s %20s %12s %13.1f %12s\n",
                (name + (name == baselineEstimator() ? "*" : "")).c_str(),
                formatNumber(jsonAt(e, {"health", "verdict"})).c_str(), cell(jsonAt(e, {"truth", "final_m"}), 15).c_str(),
                cell(jsonAt(e, {"truth", "final_pct"}), 14).c_str(), cell(jsonAt(e, {"truth", "rmse_m"}), 13).c_str(),
                cell(jsonAt(e, {"paper_metric", "max_m"}), 20).c_str(),
                cell(jsonAt(e, {"paper_metric", "affine_scale"}), 12, "%.3f").c_str(), bad,
                cell(jsonAt(e, {"timing", "median_ms"}), 12).c_str());
  }
  for (const auto& name : orderedEstimators(m["estimators"])) {
    const auto& h = jsonAt(m["estimators"][name], {"health"});
    if (formatNumber(jsonAt(h, {"verdict"})) != "healthy")
      std::printf("  %s: %s\n", name.c_str(), formatNumber(jsonAt(h, {"reason"})).c_str());
  }
  if (m["estimators"].contains(baselineEstimator())) std::printf("  * baseline (dead reckoning, no images)\n");
}

Command runCommand() {
  auto req = std::make_shared<RunRequest>();
  auto estimators = std::make_shared<std::string>(defaultEstimatorList());
  auto seed = std::make_shared<std::string>();  // checked text: seedFrom()
  auto no_plots = std::make_shared<bool>(false);
  auto no_pipeline = std::make_shared<bool>(false);
  auto no_shared_tracks = std::make_shared<bool>(false);
  Command c;
  c.add = [=](CLI::App& app) {
    auto* sub = app.add_subcommand("run", "Run a scenario: simulate, render, estimate, evaluate, report");
    sub->add_option("scenario", req->scenario, "Built-in scenario name or YAML file")->capture_default_str();
    sub->add_option("--out", req->out_dir, "Run folder to write (default: runs/<scenario>-s<seed>-<n>/)")
        ->check(nonEmpty());
    sub->add_option("--seed", *seed, "Seed (replaces the scenario's)")->check(seedNumber());
    sub->add_option("--estimators", *estimators, "Comma-separated: " + knownEstimatorList())
        ->capture_default_str();
    sub->add_option("--set", req->overrides, "Override a scenario key: dotted.key=value (repeatable)");
    sub->add_flag("--no-plots", *no_plots, "Skip PNG plots and the report");
    sub->add_flag("--frames", req->log_frames, "Also write rendered frames into the log");
    sub->add_option("--frame-cache", req->frame_cache,
                    "Frame cache folder: frames rendered once are read back by later runs of the same scene")
        ->check(nonEmpty());
    sub->add_flag("--no-pipeline", *no_pipeline,
                  "Render in the estimators' thread, one frame at a time (the same output, slower)");
    sub->add_flag("--no-shared-tracks", *no_shared_tracks,
                  "Each estimator tracks features for itself, even where its tracks are another's (the same output, slower)");
    sub->add_option("--draw-threads", req->draw_threads,
                    "Pipelined: threads drawing frames at once, each with its own copy of the scene (memory); the same output")
        ->check(CLI::Range(0, 16))
        ->capture_default_str();
    return sub;
  };
  c.run = [=]() {
    req->estimators = splitEstimatorList(*estimators);
    if (const auto s = seedFrom(*seed)) req->seed = *s;
    req->plots = !*no_plots;
    req->pipeline = !*no_pipeline;
    req->share_tracks = !*no_shared_tracks;
    req->progress = true;
    if (req->out_dir.empty()) req->out_root = "runs";
    const auto outcome = runScenario(*req);
    printRunSummary(outcome.metrics);
    std::printf("wrote the run folder %s/ (metrics.json%s)\n", outcome.out_dir.string().c_str(),
                req->plots ? ", report.html" : "");
    return 0;
  };
  return c;
}

}  // namespace tamar::tools
