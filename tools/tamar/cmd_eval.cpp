// `tamar eval`: compares an estimated trajectory with a reference one and prints one JSON object
// on stdout: the paper's spline/affine metric (sec. IV-A), ATE after Umeyama alignment, RPE and
// drift, and the unaligned error against truth; optionally the plots. See docs/evaluation.md.
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "tamar/eval/io.hpp"
#include "tamar/eval/metrics.hpp"
#include "tamar/eval/paper_metric.hpp"
#include "tamar/eval/plots.hpp"

namespace tamar::tools {
namespace {

struct EvalArgs {
  std::string reference, estimate;
  std::string format = "auto", reference_format, estimate_format;
  std::string reference_times, estimate_times;
  std::string origin;  // "lat,lon,alt" for GPS files
  std::string method = "all";
  std::string align = "se3";
  std::string window;
  double max_diff_s = 0.01;
  double offset_s = 0.0;
  std::size_t samples = 1000;
  double min_spacing_m = 1e-6;
  std::vector<double> rpe_lengths_m;
  std::string plots_dir;
  std::string title;
};

nlohmann::json statsJson(const eval::ErrorStats& s, const std::string& unit) {
  return {{"n", s.n},
          {"rmse_" + unit, s.rmse},
          {"mean_" + unit, s.mean},
          {"median_" + unit, s.median},
          {"std_" + unit, s.std_dev},
          {"min_" + unit, s.min},
          {"max_" + unit, s.max},
          {"p90_" + unit, s.p90},
          {"p95_" + unit, s.p95},
          {"p99_" + unit, s.p99}};
}

std::optional<eval::GeodeticOrigin> parseOrigin(const std::string& text) {
  if (text.empty()) return std::nullopt;
  eval::GeodeticOrigin o;
  char c1 = 0, c2 = 0;
  std::istringstream in(text);
  if (!(in >> o.latitude_deg >> c1 >> o.longitude_deg >> c2 >> o.altitude_m) || c1 != ',' || c2 != ',' || !in.eof())
    throw std::invalid_argument("--origin '" + text + "': expected LAT_DEG,LON_DEG,ALT_M");
  return o;
}

eval::Trajectory load(const std::string& file, const std::string& format, const std::string& times,
                      const std::optional<eval::GeodeticOrigin>& origin, std::string& used_format) {
  const auto f = format == "auto" ? eval::detectTrajectoryFormat(file) : eval::trajectoryFormatFromString(format);
  used_format = std::string(eval::toString(f));
  std::optional<std::filesystem::path> times_file;
  if (!times.empty()) times_file = times;
  return eval::readTrajectory(file, f, times_file, origin);
}

nlohmann::json trajectoryJson(const eval::Trajectory& t, const std::string& format) {
  nlohmann::json j = {{"file", t.source},
                      {"format", format},
                      {"poses", t.poses.size()},
                      {"length_m", eval::pathLength(t)},
                      {"has_timestamps", t.has_timestamps},
                      {"has_orientation", t.has_orientation},
                      {"repeated_timestamps", t.repeated_timestamps}};
  if (t.has_timestamps && !t.poses.empty()) {
    j["begin_s"] = nsToSeconds(t.poses.front().t_ns);
    j["end_s"] = nsToSeconds(t.poses.back().t_ns);
  }
  return j;
}

nlohmann::json paperMetricJson(const eval::PaperMetricResult& p) {
  nlohmann::json j = statsJson(p.stats, "m");
  j["affine"] = {{"A_ref_est", {{p.A_ref_est(0, 0), p.A_ref_est(0, 1), p.A_ref_est(0, 2)},
                                {p.A_ref_est(1, 0), p.A_ref_est(1, 1), p.A_ref_est(1, 2)}}},
                 {"scale", p.affine_scale},
                 {"anisotropy", p.affine_anisotropy}};
  j["reference_length_m"] = p.reference_length_m;
  j["estimate_length"] = p.estimate_length_m;
  j["points_dropped"] = {{"reference", p.reference_points_dropped}, {"estimate", p.estimate_points_dropped}};
  j["chi2_fit"] = {{"valid", p.fit.valid},          {"dof", p.fit.dof},
                   {"scale_m", p.fit.scale},        {"ks_distance", p.fit.ks_distance},
                   {"rayleigh_sigma_m", p.fit.rayleigh_sigma}, {"rayleigh_ks_distance", p.fit.rayleigh_ks_distance}};
  if (!p.fit.valid) j["chi2_fit"]["reason"] = p.fit.reason;
  return j;
}

nlohmann::json ateJson(const eval::AteResult& ate, eval::Alignment alignment) {
  nlohmann::json j = statsJson(ate.stats, "m");
  j["alignment"] = std::string(eval::toString(alignment));
  j["scale"] = ate.T_ref_est.scale;
  j["pairs_unmatched"] = ate.pairs_unmatched;
  if (ate.rotation_deg) j["rotation"] = statsJson(*ate.rotation_deg, "deg");
  return j;
}

nlohmann::json rpeJson(const eval::RpeResult& r, eval::Alignment alignment) {
  nlohmann::json j = statsJson(r.translation_m, "m");
  j["drift_pct"] = r.drift_pct;
  j["alignment"] = std::string(eval::toString(alignment));
  j["scale"] = r.scale;
  for (const auto& l : r.lengths) {
    nlohmann::json lj = statsJson(l.translation_m, "m");
    lj["length_m"] = l.length_m;
    lj["mean_pct"] = l.translation_pct.mean;
    lj["median_pct"] = l.translation_pct.median;
    if (l.rotation_deg) lj["rotation_mean_deg"] = l.rotation_deg->mean;
    j["lengths"].push_back(lj);
  }
  return j;
}

nlohmann::json truthJson(const eval::TruthResult& t) {
  nlohmann::json j = statsJson(t.stats, "m");
  j["start_error_m"] = t.start_error_m;
  j["final_error_m"] = t.final_error_m;
  j["distance_travelled_m"] = t.distance_travelled_m;
  j["final_error_pct"] = t.final_error_pct;
  j["pairs_unmatched"] = t.pairs_unmatched;
  return j;
}

/// What was compared: both trajectories, the association, the window.
nlohmann::json inputsJson(const eval::Trajectory& ref, const std::string& ref_fmt, const eval::Trajectory& est,
                          const std::string& est_fmt, const eval::AssociationOptions& assoc,
                          const std::optional<eval::TimeWindow>& window) {
  nlohmann::json out;
  out["reference"] = trajectoryJson(ref, ref_fmt);
  out["estimate"] = trajectoryJson(est, est_fmt);
  out["association"] = {{"by_index", !ref.has_timestamps || !est.has_timestamps},
                        {"max_diff_s", assoc.max_diff_s},
                        {"offset_s", assoc.offset_s}};
  if (window) out["window"] = {{"begin_s", nsToSeconds(window->begin_ns)}, {"end_s", nsToSeconds(window->end_ns)}};
  return out;
}

/// --plots: the paper's figures of what ran; the PNGs' paths.
nlohmann::json plotEval(const EvalArgs& a, const std::optional<eval::PaperMetricResult>& paper,
                        const std::optional<eval::AteResult>& ate, const std::optional<eval::TruthResult>& truth) {
  eval::RunPlotInput in;
  in.paper = paper ? &*paper : nullptr;
  in.ate = ate ? &*ate : nullptr;
  in.truth = truth ? &*truth : nullptr;
  in.title = a.title.empty() ? std::filesystem::path(a.estimate).filename().string() : a.title;
  nlohmann::json plots;
  for (const auto& p : eval::plotRun(in, a.plots_dir)) plots.push_back(p.string());
  return plots;
}

int runEval(const EvalArgs& a) {
  const auto origin = parseOrigin(a.origin);
  std::string ref_fmt, est_fmt;
  const auto ref = load(a.reference, a.reference_format.empty() ? a.format : a.reference_format, a.reference_times, origin,
                        ref_fmt);
  const auto est = load(a.estimate, a.estimate_format.empty() ? a.format : a.estimate_format, a.estimate_times, origin,
                        est_fmt);
  const auto alignment = eval::alignmentFromString(a.align);
  std::optional<eval::TimeWindow> window;
  if (!a.window.empty()) window = eval::parseTimeWindow(a.window);
  eval::AssociationOptions assoc;
  assoc.max_diff_s = a.max_diff_s;
  assoc.offset_s = a.offset_s;
  assoc.validate();

  // "paper" names the estimator; the paper's metric is "paper_metric" ("paper" still accepted).
  const std::string method = a.method == "paper" ? "paper_metric" : a.method;
  const bool all = method == "all";
  nlohmann::json out = inputsJson(ref, ref_fmt, est, est_fmt, assoc, window);

  // With --method all, a method that cannot run on these inputs (e.g. RPE without orientations)
  // reports why under its key instead of failing the others; a single method fails loudly.
  auto guarded = [&](const char* name, auto&& fn) {
    if (!all && method != name) return;
    if (!all) {
      fn();
      return;
    }
    try {
      fn();
    } catch (const std::invalid_argument& e) {
      out[name] = {{"error", e.what()}};
    }
  };

  std::optional<eval::PaperMetricResult> paper;
  std::optional<eval::AteResult> ate;
  std::optional<eval::TruthResult> truth;
  guarded("paper_metric", [&] {
    eval::PaperMetricOptions o;
    o.samples = a.samples;
    o.spline.min_point_spacing_m = a.min_spacing_m;
    paper = eval::evaluatePaperMetric(ref, est, o, window);
    out["paper_metric"] = paperMetricJson(*paper);
  });
  guarded("ate", [&] {
    eval::AteOptions o;
    o.alignment = alignment;
    o.association = assoc;
    o.window = window;
    ate = eval::evaluateAte(ref, est, o);
    out["ate"] = ateJson(*ate, alignment);
  });
  guarded("rpe", [&] {
    eval::RpeOptions o;
    o.alignment = alignment;
    o.association = assoc;
    o.window = window;
    o.lengths_m = a.rpe_lengths_m;
    out["rpe"] = rpeJson(eval::evaluateRpe(ref, est, o), alignment);
  });
  guarded("truth", [&] {
    eval::TruthOptions o;
    o.association = assoc;
    o.window = window;
    truth = eval::evaluateAgainstTruth(ref, est, o);
    out["truth"] = truthJson(*truth);
  });
  if (!all && !out.contains(method)) throw std::invalid_argument("unknown method '" + method + "'");

  if (!a.plots_dir.empty())
    if (auto plots = plotEval(a, paper, ate, truth); !plots.is_null()) out["plots"] = std::move(plots);
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

}  // namespace

Command evalCommand() {
  auto args = std::make_shared<EvalArgs>();
  Command c;
  c.add = [args](CLI::App& app) {
    auto* sub = app.add_subcommand("eval", "Evaluate an estimated trajectory against a reference (prints JSON)");
    sub->add_option("--reference", args->reference, "Reference trajectory (GPS or ground truth)")->required()->check(CLI::ExistingFile);
    sub->add_option("--estimate", args->estimate, "Estimated trajectory")->required()->check(CLI::ExistingFile);
    const auto formats = CLI::IsMember({"auto", "tum", "kitti", "euroc", "gps"});
    sub->add_option("--format", args->format, "Format of both files (auto detects from the first data line)")
        ->check(formats);
    sub->add_option("--reference-format", args->reference_format, "Format of the reference (overrides --format)")
        ->check(formats);
    sub->add_option("--estimate-format", args->estimate_format, "Format of the estimate (overrides --format)")->check(formats);
    sub->add_option("--reference-times", args->reference_times, "KITTI times file (s) of the reference")
        ->check(CLI::ExistingFile);
    sub->add_option("--estimate-times", args->estimate_times, "KITTI times file (s) of the estimate")->check(CLI::ExistingFile);
    sub->add_option("--origin", args->origin, "ENU origin LAT_DEG,LON_DEG,ALT_M for GPS files (default: first fix)");
    sub->add_option("--method", args->method, "Which evaluation")->check(CLI::IsMember({"paper_metric", "paper", "ate", "rpe", "truth", "all"}));
    sub->add_option("--align", args->align, "Alignment for ATE and RPE")->check(CLI::IsMember({"none", "se3", "sim3"}));
    sub->add_option("--window", args->window, "Time window T0:T1 (s, on the files' clock), e.g. the GPS outage");
    sub->add_option("--max-diff", args->max_diff_s, "Largest time difference of an associated pair (s)")
        ->check(nonNegativeFinite());
    sub->add_option("--offset", args->offset_s, "Added to the estimate's timestamps before association (s)")
        ->check(finiteNumber());
    sub->add_option("--samples", args->samples, "Uniform samples n of the paper metric (eq. 19)")->check(CLI::Range(3, 10000000));
    sub->add_option("--min-spacing", args->min_spacing_m,
                    "Paper metric: drop points closer than this to the previous one (m), against jitter at standstills")
        ->check(positiveFinite());
    sub->add_option("--rpe-lengths", args->rpe_lengths_m, "RPE sub-trajectory lengths (m); default 10..50 % of the length")
        ->delimiter(',')
        ->check(positiveFinite());
    sub->add_option("--plots", args->plots_dir, "Write the plots (PNG) and their CSV input into this folder")
        ->check(nonEmpty());
    sub->add_option("--title", args->title, "Plot title");
    return sub;
  };
  c.run = [args]() { return runEval(*args); };
  return c;
}

}  // namespace tamar::tools
