// The one-page HTML report of a scenario run (report.html in the run folder), and what the
// terminal summary and the study report share with it: the order estimators are shown in and
// each estimator's health verdict. Pure text generation; images are linked by relative path, so
// the folder is self-contained. The report takes whatever estimators, statuses and metric blocks
// metrics.json holds (docs/user-guide.md, "The run report").
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace tamar::tools {

struct ReportFigure {
  std::string title;     ///< caption
  std::string file;      ///< path relative to the report
};

/// The names of `estimators` (metrics.json "estimators" object, or an array of names) in the
/// report's order: the registry's (estimator_registry.hpp: ours first, then the peers), any
/// other name alphabetically, and the baseline (drawn dashed, marked "baseline") last.
std::vector<std::string> orderedEstimators(const nlohmann::json& estimators);
std::vector<std::string> orderedEstimators(std::vector<std::string> names);

/// Health verdict of one estimator block of metrics.json: {"verdict": "healthy" | "degraded" |
/// "lost", "reason": "..."}. lost: final error over 50 % of the outage distance (or no estimate
/// to evaluate); degraded: over 10 % of its frames in status degraded or lost; else healthy.
nlohmann::json assessHealth(const nlohmann::json& estimator);

/// Everything report.html shows beside metrics.json.
struct RunReport {
  nlohmann::json metrics;                                     ///< the run's metrics.json
  std::vector<ReportFigure> overview;                         ///< map overlay, truth and paper-metric overlays
  std::map<std::string, std::vector<ReportFigure>> triplets;  ///< per estimator: the paper's three figures
  std::vector<ReportFigure> frames;                           ///< sample camera frames with their tracks
  std::string plots_note;                                     ///< why figures are missing (empty: none missing)
};

/// HTML of the run report.
std::string renderReportHtml(const RunReport& report);

/// Writes `dir/report.html`; throws std::runtime_error naming the file on failure.
void writeReport(const std::filesystem::path& dir, const RunReport& report);

/// Everything a study's report.html shows (tamar montecarlo).
struct StudyReport {
  nlohmann::json summary;                 ///< summary.json
  std::vector<nlohmann::json> rows;       ///< runs.csv rows as toJson(RunRow): run, seed, estimator, status, metrics
  std::vector<std::string> vary_keys;     ///< without "vary."
  std::vector<ReportFigure> figures;      ///< distributions, then scatters, then the error histograms
  bool runs_kept = false;                 ///< runs/run_NNNNN/ exist (--keep-runs): the worst runs are linked
  std::string plots_note;
  int worst = 5;                          ///< how many worst runs to list
};

/// HTML of the study report.
std::string renderStudyHtml(const StudyReport& report);

/// Writes `dir/report.html`; throws std::runtime_error naming the file on failure.
void writeStudyReport(const std::filesystem::path& dir, const StudyReport& report);

/// Formats a number of metrics.json for a table ("-" when absent or not finite).
std::string formatNumber(const nlohmann::json& j, const char* fmt = "%.2f");

/// The value at a path of nested keys, or null.
const nlohmann::json& jsonAt(const nlohmann::json& j, std::initializer_list<const char*> path);

}  // namespace tamar::tools
