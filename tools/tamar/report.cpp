#include "report.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace tamar::tools {
namespace {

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

std::string num(const nlohmann::json& j, const char* fmt = "%.2f") {
  if (j.is_number()) {
    const double v = j.get<double>();
    if (!std::isfinite(v)) return "&ndash;";
    char b[64];
    std::snprintf(b, sizeof b, fmt, v);
    return b;
  }
  if (j.is_string()) return esc(j.get<std::string>());
  return "&ndash;";
}

const nlohmann::json& at(const nlohmann::json& j, std::initializer_list<const char*> path) {
  static const nlohmann::json kNull;
  const nlohmann::json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return kNull;
    p = &(*p)[k];
  }
  return *p;
}

}  // namespace

std::string renderReportHtml(const nlohmann::json& m, const std::vector<ReportFigure>& figures) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>Tamar run: "
    << esc(at(m, {"scenario"}).is_string() ? at(m, {"scenario"}).get<std::string>() : "?") << "</title>\n"
    << "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;color:#222}"
       "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 10px;text-align:right}"
       "th{background:#eef}td:first-child,th:first-child{text-align:left}"
       ".figs{display:flex;flex-wrap:wrap;gap:12px}.figs figure{margin:0;width:380px}"
       ".figs img{width:100%;border:1px solid #ccc}.note{color:#555;font-size:90%}</style></head><body>\n";
  h << "<h1>Tamar run: " << num(at(m, {"scenario"})) << "</h1>\n";
  h << "<p>seed " << num(at(m, {"seed"}), "%.0f") << " &middot; " << num(at(m, {"frames"}), "%.0f")
    << " frames &middot; " << num(at(m, {"distance_m"}), "%.1f") << " m travelled &middot; GPS outage "
    << num(at(m, {"outage", "start_s"}), "%.1f") << "&ndash;" << num(at(m, {"outage", "end_s"}), "%.1f") << " s ("
    << num(at(m, {"outage", "distance_m"}), "%.1f") << " m) &middot; wall " << num(at(m, {"wall_s"}), "%.1f")
    << " s &middot; real-time factor " << num(at(m, {"realtime_factor"})) << "</p>\n";
  h << "<table><tr><th>estimator</th><th>status</th><th>truth max (m)</th><th>truth RMSE (m)</th>"
       "<th>final error (m)</th><th>final error (% of outage distance)</th><th>paper max (m)</th>"
       "<th>paper mean (m)</th><th>paper RMSE (m)</th><th>median ms/frame</th><th>p99 ms/frame</th></tr>\n";
  const auto& ests = at(m, {"estimators"});
  if (ests.is_object()) {
    for (const auto& [name, e] : ests.items()) {
      h << "<tr><td>" << esc(name) << "</td><td>" << num(at(e, {"status"})) << "</td><td>"
        << num(at(e, {"truth", "max_m"})) << "</td><td>" << num(at(e, {"truth", "rmse_m"})) << "</td><td>"
        << num(at(e, {"truth", "final_m"})) << "</td><td>" << num(at(e, {"truth", "final_pct"})) << "</td><td>"
        << num(at(e, {"paper", "max_m"})) << "</td><td>" << num(at(e, {"paper", "mean_m"})) << "</td><td>"
        << num(at(e, {"paper", "rmse_m"})) << "</td><td>" << num(at(e, {"timing", "median_ms"}), "%.2f")
        << "</td><td>" << num(at(e, {"timing", "p99_ms"}), "%.2f") << "</td></tr>\n";
    }
  }
  h << "</table>\n<p class=\"note\">truth: unaligned error against the simulator's true trajectory during the "
       "GPS outage (what a navigator suffers). paper: the paper's metric (Catmull-Rom splines on a common "
       "arc-length parameter, least-squares 2D affine map, section IV-A). The paper reports 8&ndash;10 m max "
       "error typical and 20 m worst on routes of about 350 m.</p>\n";
  if (!figures.empty()) {
    h << "<div class=\"figs\">\n";
    for (const auto& f : figures)
      h << "<figure><a href=\"" << esc(f.file) << "\"><img src=\"" << esc(f.file) << "\" alt=\"" << esc(f.title)
        << "\"></a><figcaption>" << esc(f.title) << "</figcaption></figure>\n";
    h << "</div>\n";
  }
  h << "<p class=\"note\">Files: metrics.json, truth.tum, gps.tum, &lt;estimator&gt;.tum, log/ (EuRoC layout with "
       "gps0).</p>\n</body></html>\n";
  return h.str();
}

void writeReport(const std::filesystem::path& dir, const nlohmann::json& metrics,
                 const std::vector<ReportFigure>& figures) {
  const auto path = dir / "report.html";
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path.string());
  f << renderReportHtml(metrics, figures);
  if (!f) throw std::runtime_error("error writing " + path.string());
}

}  // namespace tamar::tools
