#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "estimator_registry.hpp"

namespace tamar::tools {
namespace {

using nlohmann::json;

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string str(const json& j, const std::string& fallback = "?") { return j.is_string() ? j.get<std::string>() : fallback; }

double number(const json& j) { return j.is_number() ? j.get<double>() : std::nan(""); }

/// Share (0..1) of the estimator's frames in each status, and the total frame count.
std::map<std::string, double> statusShares(const json& e, long* total_out = nullptr) {
  std::map<std::string, double> out;
  long total = 0;
  if (e.contains("statuses") && e["statuses"].is_object())
    for (const auto& [k, v] : e["statuses"].items())
      if (v.is_number()) total += v.get<long>();
  if (total > 0)
    for (const auto& [k, v] : e["statuses"].items())
      if (v.is_number()) out[k] = v.get<double>() / static_cast<double>(total);
  if (total_out) *total_out = total;
  return out;
}

std::string figureHtml(const ReportFigure& f, const char* cls) {
  return "<figure class=\"" + std::string(cls) + "\"><a href=\"" + esc(f.file) + "\"><img src=\"" + esc(f.file) +
         "\" alt=\"" + esc(f.title) + "\"></a><figcaption>" + esc(f.title) + "</figcaption></figure>\n";
}

const char* kStyle =
    "<style>body{font-family:sans-serif;max-width:1400px;margin:1.5em auto;padding:0 1em;color:#222;line-height:1.4}"
    "table{border-collapse:collapse;margin:0.8em 0;font-size:92%}td,th{border:1px solid #bbb;padding:3px 6px;"
    "text-align:right}th{background:#eef;vertical-align:bottom;font-size:88%}td:first-child,th:first-child{text-align:left}"
    "figure{margin:0.5em 0}figure.wide img{width:100%;max-width:1150px}.scroll{overflow-x:auto}figure.half{width:49%;display:inline-block;"
    "vertical-align:top}figure.half img,figure.third img{width:100%}figure.third{width:32.5%;display:inline-block;"
    "vertical-align:top}img{border:1px solid #ccc}figcaption{font-size:90%;color:#444}.note{color:#555;font-size:92%}"
    ".healthy{background:#d9f2d9}.degraded{background:#fff0c2}.lost{background:#f8d0d0}"
    "nav a{margin-right:1em}h2{border-bottom:2px solid #ccd;padding-bottom:3px;margin-top:1.6em}</style>\n";

void header(std::ostringstream& h, const json& m) {
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Tamar run: " << esc(str(m["scenario"]))
    << "</title>\n"
    << kStyle << "</head><body>\n<h1>Tamar run: " << esc(str(m["scenario"])) << ", seed "
    << formatNumber(m["seed"], "%.0f") << "</h1>\n";
  h << "<p>" << formatNumber(m["frames"], "%.0f") << " frames over " << formatNumber(m["duration_s"], "%.1f")
    << " s, " << formatNumber(m["distance_m"], "%.1f") << " m travelled. GPS outage "
    << formatNumber(jsonAt(m, {"outage", "start_s"}), "%.1f") << "&ndash;"
    << formatNumber(jsonAt(m, {"outage", "end_s"}), "%.1f") << " s ("
    << formatNumber(jsonAt(m, {"outage", "distance_m"}), "%.1f") << " m). Wall " << formatNumber(m["wall_s"], "%.1f")
    << " s, real-time factor " << formatNumber(m["realtime_factor"]) << ".</p>\n"
    << "<nav><a href=\"#truth\">against truth</a><a href=\"#table\">table</a><a href=\"#health\">health</a>"
       "<a href=\"#paper\">paper metric</a><a href=\"#frames\">camera frames</a><a href=\"#world\">world</a>"
       "<a href=\"#files\">files</a></nav>\n";
}

/// The headline: ours against the others in one sentence each, from the numbers in the table.
void headline(std::ostringstream& h, const json& ests, const std::vector<std::string>& names) {
  if (names.empty()) return;
  const auto& ours = ests[names.front()];
  h << "<p><b>" << esc(names.front()) << "</b> (ours): " << esc(str(jsonAt(ours, {"health", "verdict"})))
    << ", final error " << formatNumber(jsonAt(ours, {"truth", "final_m"})) << " m ("
    << formatNumber(jsonAt(ours, {"truth", "final_pct"})) << " % of the outage distance)";
  if (ests.contains(baselineEstimator())) {
    const double b = number(jsonAt(ests[baselineEstimator()], {"truth", "final_m"}));
    const double o = number(jsonAt(ours, {"truth", "final_m"}));
    if (std::isfinite(b) && std::isfinite(o) && o > 0) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "; dead reckoning ends %.2f m off, %.2f&times; ours", b, b / o);
      h << buf;
    }
  }
  h << ".</p>\n";
}

void figures(std::ostringstream& h, const std::vector<ReportFigure>& figs, const char* cls) {
  for (const auto& f : figs) h << figureHtml(f, cls);
}

std::vector<std::string> allStatuses(const json& ests, const std::vector<std::string>& names) {
  std::vector<std::string> preferred = {"gps_anchored", "tracking", "initialising", "degraded", "lost"};
  std::set<std::string> seen;
  for (const auto& n : names)
    for (const auto& [k, v] : statusShares(ests[n])) seen.insert(k);
  std::vector<std::string> out;
  for (const auto& s : preferred)
    if (seen.erase(s)) out.push_back(s);
  out.insert(out.end(), seen.begin(), seen.end());
  return out;
}

/// " (a, b, c tracked each frame once ...)" for metrics.json pipeline.shared_tracks, or "".
std::string sharedTracksNote(const json& m) {
  const json& groups = jsonAt(m, {"pipeline", "shared_tracks"});
  if (!groups.is_array() || groups.empty()) return "";
  std::string listed;
  for (const auto& g : groups) {
    if (!listed.empty()) listed += "; ";
    for (std::size_t i = 0; i < g.size(); ++i)
      listed += (i ? ", " : "") + (g[i].is_string() ? g[i].get<std::string>() : g[i].dump());
  }
  return " (" + listed + " tracked each frame once and shared the tracks; each one's time includes that tracking)";
}

void mainTable(std::ostringstream& h, const json& m, const std::vector<std::string>& names) {
  const auto& ests = m["estimators"];
  const auto statuses = allStatuses(ests, names);
  // vision_gain (issue 12) as whatever metrics.json holds: one number, or an object of them.
  std::set<std::string> gain_keys;
  for (const auto& n : names) {
    const auto& g = jsonAt(ests[n], {"vision_gain"});
    if (g.is_number()) gain_keys.insert("");
    if (g.is_object())
      for (const auto& [k, v] : g.items()) gain_keys.insert(k);
  }
  const bool gain = !gain_keys.empty();
  h << "<h2 id=\"table\">Every estimator, ours first</h2>\n<div class=\"scroll\"><table><tr><th>estimator</th><th>health</th>"
       "<th>final error (m)</th><th>final error (% of outage distance)</th><th>truth RMSE (m)</th>"
       "<th>truth max (m)</th>";
  for (const auto& k : gain_keys) {
    h << "<th>vision_gain";
    if (!k.empty()) h << ' ' << esc(k);
    h << " (&times;)</th>";
  }
  h << "<th>paper_metric max (m)</th><th>paper_metric mean (m)</th><th>affine_scale</th>";
  for (const auto& s : statuses) h << "<th>frames " << esc(s) << " (%)</th>";
  h << "<th>ms/frame median / p99</th></tr>\n";
  for (const auto& n : names) {
    const auto& e = ests[n];
    const std::string verdict = str(jsonAt(e, {"health", "verdict"}), "-");
    h << "<tr><td>" << esc(n) << (n == baselineEstimator() ? " (baseline)" : "") << (n == names.front() ? " (ours)" : "")
      << "</td><td class=\"" << esc(verdict) << "\">" << esc(verdict) << "</td><td>"
      << formatNumber(jsonAt(e, {"truth", "final_m"})) << "</td><td>" << formatNumber(jsonAt(e, {"truth", "final_pct"}))
      << "</td><td>" << formatNumber(jsonAt(e, {"truth", "rmse_m"})) << "</td><td>"
      << formatNumber(jsonAt(e, {"truth", "max_m"})) << "</td>";
    for (const auto& k : gain_keys)
      h << "<td>" << formatNumber(k.empty() ? jsonAt(e, {"vision_gain"}) : jsonAt(e, {"vision_gain", k.c_str()}))
        << "</td>";
    h << "<td>" << formatNumber(jsonAt(e, {"paper_metric", "max_m"})) << "</td><td>"
      << formatNumber(jsonAt(e, {"paper_metric", "mean_m"})) << "</td><td>"
      << formatNumber(jsonAt(e, {"paper_metric", "affine_scale"}), "%.3f") << "</td>";
    const auto shares = statusShares(e);
    for (const auto& s : statuses) {
      const auto it = shares.find(s);
      h << "<td>" << (it == shares.end() ? std::string("0.0") : formatNumber(json(100.0 * it->second), "%.1f")) << "</td>";
    }
    h << "<td>" << formatNumber(jsonAt(e, {"timing", "median_ms"}), "%.1f") << " / "
      << formatNumber(jsonAt(e, {"timing", "p99_ms"}), "%.1f") << "</td></tr>\n";
  }
  h << "</table></div>\n<p class=\"note\"><b>truth</b>: the estimate against the simulator's true camera track during "
       "the GPS outage, unaligned (what a navigator suffers); the final error is at the end of the outage. "
       "<b>paper_metric</b>: the paper's metric (sec. IV-A: Catmull-Rom splines on a common arc-length "
       "parameter, a least-squares 2D affine map from the estimate to GPS, then the error). Its affine fit "
       "absorbs scale and heading errors, so it cannot rank estimators: <b>affine_scale</b> is the scale that fit "
       "applied (1 = the track had the right length; 5 = it was 5&times; too short). Its floor, "
       "<b>paper_floor</b>, is the true track scored the same way against the noisy GPS: max "
       << formatNumber(jsonAt(m, {"paper_floor", "max_m"})) << " m, mean "
       << formatNumber(jsonAt(m, {"paper_floor", "mean_m"}))
       << " m here; no estimator can do much better. The paper reports 8&ndash;10 m max typical, 20 m worst "
          "on routes of about 350 m. <b>frames &lt;status&gt;</b>: the share of the estimator's frames in "
          "each status it reported."
       << (gain ? " <b>vision_gain</b>: dead reckoning's error divided by this estimator's (above 1: the images "
                  "helped)."
                : "")
       << " ms/frame: the estimator alone, wall clock, on this machine" << sharedTracksNote(m) << ".</p>\n";
}

void healthSection(std::ostringstream& h, const json& ests, const std::vector<std::string>& names) {
  h << "<h2 id=\"health\">Health</h2>\n<p class=\"note\">lost: final error over 50 % of the outage distance (or "
       "nothing to evaluate); degraded: over 10 % of the frames in status degraded or lost; else healthy.</p>\n"
       "<table><tr><th>estimator</th><th>verdict</th><th>reason</th></tr>\n";
  for (const auto& n : names) {
    const auto& e = ests[n];
    const std::string v = str(jsonAt(e, {"health", "verdict"}), "-");
    h << "<tr><td>" << esc(n) << "</td><td class=\"" << esc(v) << "\">" << esc(v) << "</td><td style=\"text-align:left\">"
      << esc(str(jsonAt(e, {"health", "reason"}), "")) << "</td></tr>\n";
  }
  h << "</table>\n";
}

/// Every numeric leaf of an estimator block not already in the tables (blocks other branches add).
void flatten(const json& j, const std::string& prefix, std::map<std::string, double>& out) {
  static const std::set<std::string> shown = {"truth", "paper_metric", "timing", "statuses", "health", "vision_gain"};
  for (const auto& [k, v] : j.items()) {
    if (prefix.empty() && shown.count(k)) continue;
    const std::string key = prefix.empty() ? k : prefix + "." + k;
    if (v.is_object()) flatten(v, key, out);
    else if (v.is_number()) out[key] = v.get<double>();
  }
}

void otherMetrics(std::ostringstream& h, const json& ests, const std::vector<std::string>& names) {
  std::map<std::string, std::map<std::string, double>> per;
  std::set<std::string> keys;
  for (const auto& n : names) {
    flatten(ests[n], "", per[n]);
    for (const auto& [k, v] : per[n]) keys.insert(k);
  }
  if (keys.empty()) return;
  h << "<h3>Further figures the estimators report</h3>\n<table><tr><th>metric</th>";
  for (const auto& n : names) h << "<th>" << esc(n) << "</th>";
  h << "</tr>\n";
  for (const auto& k : keys) {
    h << "<tr><td>" << esc(k) << "</td>";
    for (const auto& n : names) {
      const auto it = per[n].find(k);
      h << "<td>" << (it == per[n].end() ? std::string("-") : formatNumber(json(it->second), "%.4g")) << "</td>";
    }
    h << "</tr>\n";
  }
  h << "</table>\n";
}

void worldSection(std::ostringstream& h, const json& m) {
  h << "<h2 id=\"world\">The world during the outage</h2>\n";
  if (!m.contains("world") || !m["world"].is_object()) {
    h << "<p class=\"note\">This run's metrics.json has no world block.</p>\n";
    return;
  }
  h << "<table><tr><th>figure</th><th>value</th></tr>\n";
  for (const auto& [k, v] : m["world"].items())
    h << "<tr><td>" << esc(k) << "</td><td>" << (v.is_number() || v.is_null() ? formatNumber(v, "%.3g") : esc(v.dump())) << "</td></tr>\n";
  h << "</table>\n<p class=\"note\">Measured from the truth over the outage (docs/scenarios.md): speed over ground, "
       "crab angle (course minus heading), mean current and wind.</p>\n";
}

}  // namespace

std::string formatNumber(const json& j, const char* fmt) {
  if (j.is_number()) {
    const double v = j.get<double>();
    if (!std::isfinite(v)) return "-";
    char b[64];
    std::snprintf(b, sizeof b, fmt, v);
    return b;
  }
  if (j.is_string()) return esc(j.get<std::string>());
  return "-";
}

const json& jsonAt(const json& j, std::initializer_list<const char*> path) {
  static const json kNull;
  const json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return kNull;
    p = &(*p)[k];
  }
  return *p;
}

std::vector<std::string> orderedEstimators(std::vector<std::string> names) {
  std::stable_sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    const int ra = displayRank(a), rb = displayRank(b);
    return ra != rb ? ra < rb : a < b;
  });
  return names;
}

std::vector<std::string> orderedEstimators(const json& estimators) {
  std::vector<std::string> names;
  if (estimators.is_object())
    for (const auto& [k, v] : estimators.items()) names.push_back(k);
  else if (estimators.is_array())
    for (const auto& v : estimators) names.push_back(v.get<std::string>());
  return orderedEstimators(std::move(names));
}

json assessHealth(const json& e) {
  char buf[256];
  long total = 0;
  const auto shares = statusShares(e, &total);
  double bad = 0.0;
  for (const char* s : {"degraded", "lost"})
    if (const auto it = shares.find(s); it != shares.end()) bad += it->second;
  const double final_m = number(jsonAt(e, {"truth", "final_m"}));
  const double final_pct = number(jsonAt(e, {"truth", "final_pct"}));
  if (!std::isfinite(final_m) || !std::isfinite(final_pct)) {
    const std::string why = str(jsonAt(e, {"status"}), "no truth evaluation");
    return {{"verdict", "lost"}, {"reason", "no estimate to judge against truth (" + why + ")"}};
  }
  if (final_pct > 50.0) {
    std::snprintf(buf, sizeof buf, "final error %.1f m is %.0f %% of the %.0f m outage distance (over 50 %%)", final_m,
                  final_pct, number(jsonAt(e, {"truth", "distance_m"})));
    return {{"verdict", "lost"}, {"reason", buf}};
  }
  const long bad_frames = std::lround(bad * static_cast<double>(total));
  if (bad > 0.10) {
    std::snprintf(buf, sizeof buf, "%ld of %ld frames (%.0f %%) degraded or lost (over 10 %%); final error %.1f %% of distance",
                  bad_frames, total, 100.0 * bad, final_pct);
    return {{"verdict", "degraded"}, {"reason", buf}};
  }
  std::snprintf(buf, sizeof buf, "%ld of %ld frames (%.1f %%) degraded or lost; final error %.1f %% of distance", bad_frames,
                total, 100.0 * bad, final_pct);
  return {{"verdict", "healthy"}, {"reason", buf}};
}

std::string renderReportHtml(const RunReport& r) {
  const json& m = r.metrics;
  const json ests = m.contains("estimators") && m["estimators"].is_object() ? m["estimators"] : json::object();
  const auto names = orderedEstimators(ests);
  std::ostringstream h;
  header(h, m);
  headline(h, ests, names);
  if (!r.plots_note.empty()) h << "<p class=\"note\"><b>Figures missing:</b> " << esc(r.plots_note) << "</p>\n";
  h << "<h2 id=\"truth\">Against truth, unaligned</h2>\n";
  std::vector<ReportFigure> truth_figs, paper_figs;
  for (const auto& f : r.overview) (f.file.find("paper") != std::string::npos ? paper_figs : truth_figs).push_back(f);
  figures(h, truth_figs, "wide");
  mainTable(h, m, names);
  otherMetrics(h, ests, names);
  healthSection(h, ests, names);
  h << "<h2 id=\"paper\">The paper's metric and its triplet</h2>\n<p class=\"note\">Each estimator's track after the "
       "paper's affine fit to GPS, its error against distance and the error histogram with a chi-square fit (the "
       "paper's figures, sec. IV-B). After the fit even a track several times too short looks on course: read "
       "affine_scale beside it.</p>\n";
  figures(h, paper_figs, "wide");
  for (const auto& n : names) {
    const auto it = r.triplets.find(n);
    if (it == r.triplets.end() || it->second.empty()) continue;
    h << "<h3>" << esc(n) << ": paper_metric max " << formatNumber(jsonAt(ests[n], {"paper_metric", "max_m"}))
      << " m, affine_scale " << formatNumber(jsonAt(ests[n], {"paper_metric", "affine_scale"}), "%.3f") << "</h3>\n";
    figures(h, it->second, "third");
  }
  h << "<h2 id=\"frames\">Camera frames</h2>\n";
  if (r.frames.empty()) h << "<p class=\"note\">No sample frames (no outage, or figures not drawn).</p>\n";
  figures(h, r.frames, "half");
  worldSection(h, m);
  h << "<h2 id=\"files\">Files</h2>\n<p class=\"note\">metrics.json (every figure above), truth.tum, gps.tum (every GPS "
       "epoch's measurement, the reference of the paper metric), gps_received.tum (the fixes the estimators were "
       "given: none in the outage), &lt;estimator&gt;.tum (TUM: t x y z qx qy qz qw, camera in world ENU), plots/ (each estimator's plot "
       "input as CSV), log/ (the sensor log: a EuRoC dataset with ground truth and Kalibr calibration, "
       "docs/hil.md).</p>\n</body></html>\n";
  return h.str();
}

void writeReport(const std::filesystem::path& dir, const RunReport& report) {
  const auto path = dir / "report.html";
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path.string());
  f << renderReportHtml(report);
  if (!f) throw std::runtime_error("error writing " + path.string());
}

namespace {

void studyTables(std::ostringstream& h, const json& summary, const std::vector<std::string>& names) {
  const auto& ests = summary["estimators"];
  if (summary.contains("best_share") && summary["best_share"].is_object()) {
    h << "<h2 id=\"best\">best_share: how often each estimator was the best</h2>\n<table><tr><th>metric (lowest "
         "wins)</th>";
    for (const auto& n : names) h << "<th>" << esc(n) << "</th>";
    h << "</tr>\n";
    for (const auto& [metric, shares] : summary["best_share"].items()) {
      h << "<tr><td>" << esc(metric) << "</td>";
      for (const auto& n : names) h << "<td>" << formatNumber(json(100.0 * number(jsonAt(shares, {n.c_str()}))), "%.0f") << " %</td>";
      h << "</tr>\n";
    }
    h << "</table>\n<p class=\"note\">The share of runs in which the estimator had the lowest value of the "
         "metric (a failed run counts for nobody).</p>\n";
  }
  h << "<h2 id=\"summary\">Per estimator across runs</h2>\n<table><tr><th>estimator</th><th>metric</th><th>n</th>"
       "<th>median</th><th>mean</th><th>p90</th></tr>\n";
  for (const auto& n : names) {
    const auto& mm = jsonAt(ests, {n.c_str(), "metrics"});
    if (!mm.is_object()) continue;
    for (const auto& [metric, st] : mm.items()) {
      if (metric.rfind("vary.", 0) == 0) continue;
      h << "<tr><td>" << esc(n) << (n == baselineEstimator() ? " (baseline)" : "") << "</td><td>" << esc(metric)
        << "</td><td>" << formatNumber(jsonAt(st, {"n"}), "%.0f") << "</td><td>" << formatNumber(jsonAt(st, {"median"}))
        << "</td><td>" << formatNumber(jsonAt(st, {"mean"})) << "</td><td>" << formatNumber(jsonAt(st, {"p90"}))
        << "</td></tr>\n";
    }
  }
  h << "</table>\n";
}

void worstRuns(std::ostringstream& h, const StudyReport& r, const std::string& ours) {
  std::vector<const json*> mine;
  for (const auto& row : r.rows)
    if (str(row["estimator"]) == ours) mine.push_back(&row);
  const auto value = [](const json* row) {
    const double v = number(jsonAt(*row, {"metrics", "truth.final_m"}));
    return std::isfinite(v) ? v : std::numeric_limits<double>::infinity();  // failed runs are the worst
  };
  std::stable_sort(mine.begin(), mine.end(), [&](const json* a, const json* b) { return value(a) > value(b); });
  if (mine.size() > static_cast<std::size_t>(r.worst)) mine.resize(static_cast<std::size_t>(r.worst));
  h << "<h2 id=\"worst\">The worst runs of " << esc(ours) << "</h2>\n<table><tr><th>run</th><th>seed</th>"
       "<th>final error (m)</th><th>final error (% of distance)</th><th>status</th>";
  for (const auto& k : r.vary_keys) h << "<th>" << esc(k) << "</th>";
  h << "<th>folder</th></tr>\n";
  for (const json* row : mine) {
    char dir[32];
    std::snprintf(dir, sizeof dir, "runs/run_%05d/", (*row)["run"].get<int>());
    h << "<tr><td>" << (*row)["run"].get<int>() << "</td><td>" << esc((*row)["seed"].dump()) << "</td><td>"
      << formatNumber(jsonAt(*row, {"metrics", "truth.final_m"})) << "</td><td>"
      << formatNumber(jsonAt(*row, {"metrics", "truth.final_pct"})) << "</td><td>" << esc(str((*row)["status"]))
      << "</td>";
    for (const auto& k : r.vary_keys)
      h << "<td>" << formatNumber(jsonAt(*row, {"metrics", ("vary." + k).c_str()}), "%.4g") << "</td>";
    if (r.runs_kept)
      h << "<td><a href=\"" << dir << "\">" << dir << "</a> (<a href=\"" << dir << "metrics.json\">metrics.json</a>)</td>";
    else
      h << "<td class=\"note\">not kept (--keep-runs)</td>";
    h << "</tr>\n";
  }
  h << "</table>\n<p class=\"note\">Any run is reproduced alone with <code>tamar run SCENARIO --seed SEED</code> "
       "plus the study's --set and the run's drawn values as --set.</p>\n";
}

}  // namespace

std::string renderStudyHtml(const StudyReport& r) {
  const json& s = r.summary;
  const auto names = orderedEstimators(jsonAt(s, {"estimators"}));
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Tamar study: "
    << esc(str(s["scenario"])) << "</title>\n" << kStyle << "</head><body>\n<h1>Tamar Monte-Carlo study: "
    << esc(str(s["scenario"])) << "</h1>\n<p>" << formatNumber(jsonAt(s, {"runs"}), "%.0f") << " runs from seed base "
    << formatNumber(jsonAt(s, {"seed_base"}), "%.0f") << " on " << formatNumber(jsonAt(s, {"ranks"}), "%.0f")
    << " rank(s), wall " << formatNumber(jsonAt(s, {"wall_s"}), "%.1f") << " s.";
  if (!r.vary_keys.empty()) {
    h << " Drawn per run:";
    for (const auto& k : r.vary_keys) h << " <code>" << esc(k) << "</code>";
    h << ".";
  }
  h << " Errors are against the simulator's truth during the outage, unaligned, unless named paper_metric "
       "(the paper's affine-aligned metric, which cannot rank estimators).</p>\n"
       "<nav><a href=\"#best\">best_share</a><a href=\"#summary\">summary</a><a href=\"#figures\">distributions"
       "</a><a href=\"#worst\">worst runs</a></nav>\n";
  if (!r.plots_note.empty()) h << "<p class=\"note\"><b>Figures missing:</b> " << esc(r.plots_note) << "</p>\n";
  studyTables(h, s, names);
  h << "<h2 id=\"figures\">Distributions across runs</h2>\n";
  figures(h, r.figures, "half");
  if (!names.empty()) worstRuns(h, r, names.front());
  h << "<p class=\"note\">Files: runs.csv (one row per run and estimator), summary.json, timing.csv, "
       "errors_&lt;estimator&gt;.csv.</p>\n</body></html>\n";
  return h.str();
}

void writeStudyReport(const std::filesystem::path& dir, const StudyReport& report) {
  const auto path = dir / "report.html";
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path.string());
  f << renderStudyHtml(report);
  if (!f) throw std::runtime_error("error writing " + path.string());
}

}  // namespace tamar::tools
