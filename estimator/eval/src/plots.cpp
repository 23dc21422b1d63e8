#include "tamar/eval/plots.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>

extern char** environ;

#ifndef TAMAR_PLOTS_DIR
#error "TAMAR_PLOTS_DIR must be defined by the build"
#endif

namespace tamar::eval {
namespace {

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

/// Seconds with 9 decimals: "%.10g" would round 1.4e9 s (EuRoC stamps) to whole seconds.
std::string seconds(TimeNs t_ns) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.9f", nsToSeconds(t_ns));
  return buf;
}

std::ofstream openCsv(const std::filesystem::path& file) {
  std::ofstream out(file);
  if (!out) throw std::runtime_error("plot input: cannot write '" + file.string() + "'");
  return out;
}

void closeCsv(std::ofstream& out, const std::filesystem::path& file) {
  out.flush();
  if (!out) throw std::runtime_error("plot input: write to '" + file.string() + "' failed");
}

std::string readTail(const std::filesystem::path& file, std::size_t max_chars) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string s = ss.str();
  if (s.size() > max_chars) {
    std::string tail("...");
    tail.append(s, s.size() - max_chars, std::string::npos);
    s.swap(tail);
  }
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

/// Runs argv[0] with argv (no shell), stdout and stderr into `log`; returns the exit status or -1.
int runProcess(const std::vector<std::string>& args, const std::filesystem::path& log) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::filesystem::path scriptsDir(const PlotOptions& o) { return o.scripts_dir.empty() ? defaultPlotScriptsDir() : o.scripts_dir; }

/// Runs a plot script; throws with the script's own message when it fails.
void runScript(const PlotOptions& options, const std::string& script, std::vector<std::string> args,
               const std::filesystem::path& log) {
  options.validate();
  // Probe once per interpreter and process: importing matplotlib costs a second or two.
  static std::mutex mutex;
  static std::map<std::string, PlotCapability> probed;
  PlotCapability cap;
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = probed.find(options.python.string());
    if (it == probed.end()) it = probed.emplace(options.python.string(), probePlotting(options)).first;
    cap = it->second;
  }
  if (!cap.available) throw std::runtime_error("cannot plot: " + cap.detail);
  const auto path = scriptsDir(options) / script;
  if (!std::filesystem::is_regular_file(path))
    throw std::runtime_error("cannot plot: script '" + path.string() + "' not found (set TAMAR_PLOTS_DIR)");
  args.insert(args.begin(), {options.python.string(), path.string()});
  const int rc = runProcess(args, log);
  if (rc != 0)
    throw std::runtime_error("plot script '" + path.string() + "' failed (exit " + std::to_string(rc) + "): " +
                             readTail(log, 1500));
}

void requirePng(const std::filesystem::path& png) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(png, ec) || std::filesystem::file_size(png, ec) == 0)
    throw std::runtime_error("plot script did not write '" + png.string() + "'");
}

}  // namespace

void PlotOptions::validate() const {
  if (python.empty()) throw std::invalid_argument("PlotOptions.python must name an interpreter");
}

std::filesystem::path defaultPlotScriptsDir() {
  if (const char* env = std::getenv("TAMAR_PLOTS_DIR"); env != nullptr && *env != '\0') return env;
  return TAMAR_PLOTS_DIR;
}

PlotCapability probePlotting(const PlotOptions& options) {
  PlotCapability cap;
  if (options.python.empty() || ::access(options.python.c_str(), X_OK) != 0) {
    cap.detail = std::string("'") + options.python.string() + "' is not an executable Python 3 (apt-get install python3)";
    return cap;
  }
  static std::atomic<int> counter{0};
  const auto log = std::filesystem::temp_directory_path() /
                   ("tamar-plot-probe-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".log");
  const int rc = runProcess({options.python.string(), "-c", "import matplotlib; print(matplotlib.__version__)"}, log);
  const std::string out = readTail(log, 400);
  std::error_code ec;
  std::filesystem::remove(log, ec);
  if (rc != 0) {
    cap.detail = "matplotlib is not importable by '" + options.python.string() +
                 "' (apt-get install python3-matplotlib): " + out;
    return cap;
  }
  cap.available = true;
  cap.detail = "matplotlib " + out + " (" + options.python.string() + ")";
  return cap;
}

void writeRunPlotInput(const RunPlotInput& input, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir)) throw std::runtime_error("plot input: cannot create folder '" + dir.string() + "'");
  const auto meta_path = dir / "meta.csv";
  auto meta = openCsv(meta_path);
  meta << "key,value\n";
  meta << "title," << (input.title.empty() ? std::string("run") : input.title) << '\n';
  if (input.background) {
    const auto& b = *input.background;
    meta << "background," << std::filesystem::absolute(b.image).string() << '\n'
         << "background_x_min_m," << num(b.x_min_m) << "\nbackground_x_max_m," << num(b.x_max_m) << '\n'
         << "background_y_min_m," << num(b.y_min_m) << "\nbackground_y_max_m," << num(b.y_max_m) << '\n';
  }
  if (const auto* p = input.paper) {
    const auto f = dir / "paper_samples.csv";
    auto out = openCsv(f);
    out << "u,distance_m,ref_x_m,ref_y_m,est_x_m,est_y_m,error_m\n";
    for (std::size_t k = 0; k < p->n; ++k)
      out << num(p->u[k]) << ',' << num(p->distance_m[k]) << ',' << num(p->reference_xy_m[k].x()) << ','
          << num(p->reference_xy_m[k].y()) << ',' << num(p->estimate_aligned_xy_m[k].x()) << ','
          << num(p->estimate_aligned_xy_m[k].y()) << ',' << num(p->error_m[k]) << '\n';
    closeCsv(out, f);
    meta << "paper_rmse_m," << num(p->stats.rmse) << "\npaper_mean_m," << num(p->stats.mean) << "\npaper_median_m,"
         << num(p->stats.median) << "\npaper_max_m," << num(p->stats.max) << "\nreference_length_m,"
         << num(p->reference_length_m) << '\n';
    if (p->fit.valid) meta << "chi2_dof," << num(p->fit.dof) << "\nchi2_scale_m," << num(p->fit.scale) << '\n';
    if (p->fit.rayleigh_sigma > 0.0) meta << "rayleigh_sigma_m," << num(p->fit.rayleigh_sigma) << '\n';
  }
  if (const auto* t = input.truth) {
    const auto f = dir / "truth_samples.csv";
    auto out = openCsv(f);
    out << "t_s,distance_m,error_m\n";
    for (std::size_t k = 0; k < t->error_m.size(); ++k)
      out << seconds(t->t_ns[k]) << ',' << num(t->distance_m[k]) << ',' << num(t->error_m[k]) << '\n';
    closeCsv(out, f);
    meta << "truth_final_error_m," << num(t->final_error_m) << "\ntruth_final_error_pct," << num(t->final_error_pct) << '\n';
  }
  if (const auto* a = input.ate) {
    const auto f = dir / "ate_samples.csv";
    auto out = openCsv(f);
    out << "t_s,distance_m,ref_x_m,ref_y_m,est_x_m,est_y_m,error_m\n";
    for (std::size_t k = 0; k < a->error_m.size(); ++k)
      out << seconds(a->t_ns[k]) << ',' << num(a->distance_m[k]) << ',' << num(a->reference_m[k].x()) << ','
          << num(a->reference_m[k].y()) << ',' << num(a->estimate_aligned_m[k].x()) << ','
          << num(a->estimate_aligned_m[k].y()) << ',' << num(a->error_m[k]) << '\n';
    closeCsv(out, f);
    meta << "ate_alignment," << toString(a->alignment) << "\nate_rmse_m," << num(a->stats.rmse) << '\n';
  }
  closeCsv(meta, meta_path);
}

namespace {

/// The PNGs plot_run.py writes for `input` into `dir`.
std::vector<std::filesystem::path> runPngs(const RunPlotInput& input, const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> pngs;
  if (input.paper != nullptr || input.ate != nullptr)
    for (const char* name : {"trajectories.png", "error_vs_distance.png", "error_histogram.png"}) pngs.push_back(dir / name);
  if (input.truth != nullptr) pngs.push_back(dir / "truth_error.png");
  return pngs;
}

}  // namespace

std::vector<RunPlots> plotRuns(const std::vector<RunPlotInput>& inputs, const std::vector<std::filesystem::path>& dirs,
                               const PlotOptions& options, bool inputs_written) {
  if (inputs.size() != dirs.size()) throw std::invalid_argument("plotRuns: one directory per input");
  std::vector<RunPlots> out(inputs.size());
  std::vector<std::string> args;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    if (inputs[i].paper == nullptr && inputs[i].truth == nullptr && inputs[i].ate == nullptr) {
      out[i].error = "nothing to plot (no paper, truth or ATE result)";
      continue;
    }
    if (!inputs_written) writeRunPlotInput(inputs[i], dirs[i]);
    for (const auto& png : runPngs(inputs[i], dirs[i])) std::filesystem::remove(png);  // none left from before
    args.insert(args.end(), {"--input", dirs[i].string(), "--output", dirs[i].string()});
  }
  if (args.empty()) throw std::invalid_argument("plotRuns: nothing to plot");
  std::string script_error;
  try {
    // One input: its log beside its plots; several: one log in their common parent.
    runScript(options, "plot_run.py", args, (dirs.size() == 1 ? dirs.front() : dirs.front().parent_path()) / "plot_run.log");
  } catch (const std::runtime_error& e) {
    script_error = e.what();  // some inputs failed: told apart by their PNGs below
  }
  std::size_t plotted = 0;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    if (!out[i].error.empty()) continue;
    try {
      const auto pngs = runPngs(inputs[i], dirs[i]);
      for (const auto& p : pngs) requirePng(p);
      out[i].pngs = pngs;
      ++plotted;
    } catch (const std::runtime_error& e) {
      out[i].error = script_error.empty() ? e.what() : script_error;
    }
  }
  if (plotted == 0 && !script_error.empty()) throw std::runtime_error(script_error);
  return out;
}

std::vector<std::filesystem::path> plotRun(const RunPlotInput& input, const std::filesystem::path& dir,
                                           const PlotOptions& options) {
  if (input.paper == nullptr && input.truth == nullptr && input.ate == nullptr)
    throw std::invalid_argument("plotRun: nothing to plot (no paper, truth or ATE result)");
  auto plots = plotRuns({input}, {dir}, options);
  if (!plots.front().error.empty()) throw std::runtime_error(plots.front().error);
  return std::move(plots.front().pngs);
}

void plotErrorDistribution(const std::filesystem::path& csv, const std::filesystem::path& png, const std::string& title,
                           const PlotOptions& options, const ChiSquareFit* fit) {
  auto log = png;
  log.replace_extension(".log");
  std::vector<std::string> args = {"--input", csv.string(), "--output", png.string(), "--title", title};
  if (fit != nullptr && fit->valid) args.insert(args.end(), {"--dof", num(fit->dof), "--scale", num(fit->scale)});
  runScript(options, "plot_error_distribution.py", args, log);
  requirePng(png);
}

void plotEstimatorComparison(const std::filesystem::path& csv, const std::filesystem::path& png, const std::string& title,
                             const std::string& value_label, const PlotOptions& options) {
  auto log = png;
  log.replace_extension(".log");
  runScript(options, "plot_comparison.py",
            {"--input", csv.string(), "--output", png.string(), "--title", title, "--ylabel", value_label}, log);
  requirePng(png);
}

void writeErrorDistributionCsv(const std::vector<std::vector<double>>& errors_per_run_m, const std::filesystem::path& csv) {
  auto out = openCsv(csv);
  out << "run,error_m\n";
  for (std::size_t r = 0; r < errors_per_run_m.size(); ++r)
    for (double e : errors_per_run_m[r]) out << r << ',' << num(e) << '\n';
  closeCsv(out, csv);
}

namespace {
std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}
}  // namespace

std::vector<std::filesystem::path> plotRunOverview(const std::filesystem::path& run_dir,
                                                   const std::vector<std::string>& estimators,
                                                   const std::string& baseline, const PlotOptions& options) {
  runScript(options, "plot_report.py",
            {"--run", run_dir.string(), "--estimators", joined(estimators), "--baseline", baseline}, run_dir / "plot_report.log");
  std::vector<std::filesystem::path> pngs;
  for (const char* name : {"overview_map.png", "truth_error_overlay.png", "paper_metric_overlay.png"})
    pngs.push_back(run_dir / name);
  for (const auto& p : pngs) requirePng(p);
  return pngs;
}

std::vector<std::filesystem::path> plotStudy(const std::filesystem::path& runs_csv, const std::filesystem::path& out_dir,
                                             const std::vector<std::string>& estimators,
                                             const std::vector<std::string>& metrics,
                                             const std::vector<std::string>& vary_keys,
                                             const std::string& scatter_metric, const std::string& baseline,
                                             const PlotOptions& options) {
  runScript(options, "plot_study.py",
            {"--input", runs_csv.string(), "--output", out_dir.string(), "--estimators", joined(estimators), "--metrics",
             joined(metrics), "--vary", joined(vary_keys), "--scatter-metric", scatter_metric, "--baseline", baseline},
            out_dir / "plot_study.log");
  std::vector<std::filesystem::path> pngs;
  for (const auto& m : metrics) pngs.push_back(out_dir / ("study_" + m + ".png"));
  for (const auto& k : vary_keys) pngs.push_back(out_dir / ("scatter_" + k + ".png"));
  for (const auto& p : pngs) requirePng(p);
  return pngs;
}

}  // namespace tamar::eval
