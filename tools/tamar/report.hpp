// The one-page HTML report of a scenario run: the figures that matter, per estimator, and the
// plots beside them. Pure text generation; images are linked by relative path.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace tamar::tools {

struct ReportFigure {
  std::string title;     ///< caption
  std::string file;      ///< path relative to the report
};

/// HTML for `metrics` (the run's metrics.json) and `figures`.
std::string renderReportHtml(const nlohmann::json& metrics, const std::vector<ReportFigure>& figures);

/// Writes `dir/report.html`; throws std::runtime_error naming the file on failure.
void writeReport(const std::filesystem::path& dir, const nlohmann::json& metrics,
                 const std::vector<ReportFigure>& figures);

}  // namespace tamar::tools
