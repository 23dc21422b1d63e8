// `tamar run [SCENARIO] --out DIR [--seed N] [--estimators LIST] [--set key=value ...]`
#include <cmath>
#include <cstdio>

#include "commands.hpp"
#include "scenario_runner.hpp"

namespace tamar::tools {
namespace {

std::string fmt(const nlohmann::json& j, const char* key1, const char* key2) {
  if (!j.contains(key1) || !j[key1].contains(key2) || !j[key1][key2].is_number()) return "   -   ";
  char b[32];
  std::snprintf(b, sizeof b, "%7.2f", j[key1][key2].get<double>());
  return b;
}

}  // namespace

void printRunSummary(const nlohmann::json& m) {
  std::printf("scenario %s  seed %s  frames %s  distance %.1f m  outage %.1f m  wall %.1f s  real-time x%.2f\n",
              m["scenario"].get<std::string>().c_str(), m["seed"].dump().c_str(), m["frames"].dump().c_str(),
              m["distance_m"].get<double>(), m["outage"]["distance_m"].get<double>(), m["wall_s"].get<double>(),
              m["realtime_factor"].get<double>());
  std::printf("%-13s %9s %9s %9s %9s %9s %9s  %s\n", "estimator", "truth.max", "truth.fin", "fin.%dist", "paper.max",
              "paper.mean", "ms/frame", "status");
  for (const auto& [name, e] : m["estimators"].items()) {
    std::printf("%-13s %9s %9s %9s %9s %9s %9s  %s\n", name.c_str(), fmt(e, "truth", "max_m").c_str(),
                fmt(e, "truth", "final_m").c_str(), fmt(e, "truth", "final_pct").c_str(),
                fmt(e, "paper", "max_m").c_str(), fmt(e, "paper", "mean_m").c_str(),
                fmt(e, "timing", "median_ms").c_str(), e["status"].get<std::string>().c_str());
  }
}

Command runCommand() {
  auto req = std::make_shared<RunRequest>();
  auto estimators = std::make_shared<std::string>("tamar,paper,essential5pt,opengv2pt,deadreckoning");
  auto seed = std::make_shared<std::int64_t>(-1);
  auto no_plots = std::make_shared<bool>(false);
  Command c;
  c.add = [=](CLI::App& app) {
    auto* sub = app.add_subcommand("run", "Run a scenario: simulate, render, estimate, evaluate, report");
    sub->add_option("scenario", req->scenario, "Built-in scenario name or YAML file")->capture_default_str();
    sub->add_option("--out", req->out_dir, "Run folder to write")->required();
    sub->add_option("--seed", *seed, "Seed (replaces the scenario's)");
    sub->add_option("--estimators", *estimators, "Comma-separated: " + knownEstimatorList())
        ->capture_default_str();
    sub->add_option("--set", req->overrides, "Override a scenario key: dotted.key=value (repeatable)");
    sub->add_flag("--no-plots", *no_plots, "Skip PNG plots and the report");
    sub->add_flag("--frames", req->log_frames, "Also write rendered frames into the log");
    return sub;
  };
  c.run = [=]() {
    req->estimators.clear();
    std::string s = *estimators;
    for (std::size_t p = 0; p != std::string::npos;) {
      const auto q = s.find(',', p);
      const std::string item = s.substr(p, q == std::string::npos ? q : q - p);
      if (!item.empty()) req->estimators.push_back(item);
      p = q == std::string::npos ? q : q + 1;
    }
    if (*seed >= 0) req->seed = static_cast<std::uint64_t>(*seed);
    req->plots = !*no_plots;
    req->progress = true;
    const auto m = runScenario(*req).metrics;
    printRunSummary(m);
    std::printf("wrote %s\n", (req->out_dir / "metrics.json").string().c_str());
    return 0;
  };
  return c;
}

}  // namespace tamar::tools
