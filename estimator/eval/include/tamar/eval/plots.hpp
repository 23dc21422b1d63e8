// Plots as PNG, drawn by the scripts in tools/plots/ with Debian's matplotlib on /usr/bin/python3
// (docs/evaluation.md says why matplotlib and not VTK charts). This helper writes the scripts'
// CSV input and runs them; it fails with a clear message when python3 or matplotlib is missing
// or a script fails (the script's own message is quoted).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tamar/eval/metrics.hpp"
#include "tamar/eval/paper_metric.hpp"

namespace tamar::eval {

struct PlotOptions {
  /// Debian's interpreter, explicitly: a python3 earlier on PATH may lack matplotlib.
  std::filesystem::path python = "/usr/bin/python3";
  /// Folder of the plot scripts; defaultPlotScriptsDir() when empty.
  std::filesystem::path scripts_dir;

  void validate() const;
};

/// $TAMAR_PLOTS_DIR when set, else tools/plots in the source tree this library was built from.
std::filesystem::path defaultPlotScriptsDir();

struct PlotCapability {
  bool available = false;
  std::string detail;  ///< matplotlib's version, or what is missing
};
/// Runs `python -c "import matplotlib"`; never throws.
PlotCapability probePlotting(const PlotOptions& options = {});

/// A top-down image of the scene with the world extents it covers (ENU, m).
struct MapBackground {
  std::filesystem::path image;
  double x_min_m = 0.0, x_max_m = 0.0, y_min_m = 0.0, y_max_m = 0.0;
};

/// What one run's plots show; any of the results may be absent.
struct RunPlotInput {
  const PaperMetricResult* paper = nullptr;
  const TruthResult* truth = nullptr;
  const AteResult* ate = nullptr;
  std::string title;
  std::optional<MapBackground> background;
};

/// Writes paper_samples.csv, truth_samples.csv, ate_samples.csv (those present) and meta.csv
/// into `dir` (created), without plotting.
void writeRunPlotInput(const RunPlotInput& input, const std::filesystem::path& dir);

/// writeRunPlotInput, then plot_run.py: the paper's triplet (trajectories after alignment, error
/// against distance travelled, error histogram with the chi-square fit), plus the unaligned
/// error against truth when given. Returns the PNGs written. Throws std::runtime_error.
std::vector<std::filesystem::path> plotRun(const RunPlotInput& input, const std::filesystem::path& dir,
                                           const PlotOptions& options = {});

/// One run's plots per estimator of a run, as plotRun, by one Python interpreter.
struct RunPlots {
  std::vector<std::filesystem::path> pngs;  ///< empty when `error` is set
  std::string error;                        ///< why this one was not plotted
};
/// plotRun over inputs[i] -> dirs[i] (the same size), drawn by a single plot_run.py (each
/// interpreter's matplotlib import costs about half a second). A failure of one input is
/// reported in its own RunPlots; throws std::runtime_error only when none can be plotted.
/// `inputs_written`: writeRunPlotInput has already written each input into its directory (so
/// that other readers of those files can start first), else plotRuns writes them.
std::vector<RunPlots> plotRuns(const std::vector<RunPlotInput>& inputs, const std::vector<std::filesystem::path>& dirs,
                               const PlotOptions& options = {}, bool inputs_written = false);

/// Monte-Carlo error distribution over many runs: `csv` has a header and the columns
/// `run,error_m` (one row per sample). Histogram with a scaled chi-square fit: `fit` when given
/// and valid (fitChiSquare over all samples, maximum likelihood), else the script's moment fit.
void plotErrorDistribution(const std::filesystem::path& csv, const std::filesystem::path& png,
                           const std::string& title, const PlotOptions& options = {},
                           const ChiSquareFit* fit = nullptr);

/// Estimator comparison: `csv` has a header and the columns `estimator,run,value` (one row per
/// run and estimator). Box plots per estimator; `value_label` names the quantity and unit.
void plotEstimatorComparison(const std::filesystem::path& csv, const std::filesystem::path& png,
                             const std::string& title, const std::string& value_label,
                             const PlotOptions& options = {});

/// plot_report.py over a run folder (metrics.json, truth.tum, gps.tum, <estimator>.tum and
/// plots/<estimator>/*_samples.csv as `tamar run` writes them): one map with truth, GPS, the
/// outage and every estimator unaligned, and the truth error and the paper metric against
/// distance for every estimator, drawn in `estimators` order (`baseline` dashed). Returns the
/// PNGs written into `run_dir`. Throws std::runtime_error.
std::vector<std::filesystem::path> plotRunOverview(const std::filesystem::path& run_dir,
                                                   const std::vector<std::string>& estimators,
                                                   const std::string& baseline, const PlotOptions& options = {});

/// plot_study.py over a study's runs.csv: per metric a box plot of every estimator across runs
/// (study_<metric>.png), per varied key a scatter of `scatter_metric` against the drawn value
/// (scatter_<key>.png, `vary_keys` without the "vary." prefix). Returns the PNGs written.
std::vector<std::filesystem::path> plotStudy(const std::filesystem::path& runs_csv, const std::filesystem::path& out_dir,
                                             const std::vector<std::string>& estimators,
                                             const std::vector<std::string>& metrics,
                                             const std::vector<std::string>& vary_keys,
                                             const std::string& scatter_metric, const std::string& baseline,
                                             const PlotOptions& options = {});

/// Writes `run,error_m` rows for plotErrorDistribution.
void writeErrorDistributionCsv(const std::vector<std::vector<double>>& errors_per_run_m,
                               const std::filesystem::path& csv);

}  // namespace tamar::eval
