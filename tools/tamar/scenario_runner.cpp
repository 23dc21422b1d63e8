#include "scenario_runner.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "estimator_config.hpp"
#include "report.hpp"
#include "scenario_setup.hpp"
#include "tamar/estimator/visual_odometry.hpp"
#include "tamar/eval/io.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/eval/metrics.hpp"
#include "tamar/eval/paper_metric.hpp"
#include "tamar/eval/plots.hpp"
#include "tamar/eval/statistics.hpp"
#include "tamar/peers/peer_odometry.hpp"
#include "tamar/scenes/estuary.hpp"
#include "tamar/scenes/renderer.hpp"
#include "tamar/sim/scenario.hpp"
#include "tamar/sim/siimu02.hpp"
#include "tamar/sim/simulator.hpp"

namespace tamar::tools {
namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

struct EstimatorRun {
  std::unique_ptr<Odometry> odometry;
  eval::Trajectory trajectory;
  std::vector<double> frame_ms;
  std::map<std::string, int> status_counts;
};

eval::StampedPose toStamped(TimeNs t, const Eigen::Isometry3d& T_world_cam) {
  eval::StampedPose p;
  p.t_ns = t;
  p.p_body_in_world_m = T_world_cam.translation();
  p.q_world_body = Eigen::Quaterniond(T_world_cam.linear()).normalized();
  return p;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::unique_ptr<Odometry> makeEstimator(const std::string& name, const EstimatorConfig& config) {
  if (name == "paper") return std::make_unique<VisualOdometry>(config.paper);
  if (name == "essential5pt") return std::make_unique<peers::PeerOdometry>(peers::PeerMethod::kEssential5pt, config.peers);
  if (name == "opengv2pt") return std::make_unique<peers::PeerOdometry>(peers::PeerMethod::kOpengv2pt, config.peers);
  throw std::invalid_argument("unknown estimator '" + name + "' (known: paper, essential5pt, opengv2pt)");
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// The frame's pixel classes beside its image: DIR/mav0/cam0/labels/<t_ns>.png (docs/rendering.md).
void writeLabels(const std::filesystem::path& log_dir, std::int64_t t_ns, const cv::Mat& labels) {
  const std::filesystem::path dir = log_dir / "mav0/cam0/labels";
  std::filesystem::create_directories(dir);
  const std::filesystem::path p = dir / (std::to_string(t_ns) + ".png");
  if (!cv::imwrite(p.string(), labels)) throw std::runtime_error("run: cannot write '" + p.string() + "'");
}

}  // namespace

std::vector<std::string> knownEstimators() { return {"paper", "essential5pt", "opengv2pt"}; }

void RunRequest::validate() const {
  if (scenario.empty()) throw std::invalid_argument("run: scenario must not be empty");
  if (estimators.empty()) throw std::invalid_argument("run: at least one estimator is needed");
  const auto known = knownEstimators();
  for (const auto& e : estimators)
    if (std::find(known.begin(), known.end(), e) == known.end())
      throw std::invalid_argument("run: unknown estimator '" + e + "' (known: paper, essential5pt, opengv2pt)");
}

std::filesystem::path resolveScenario(const std::string& s) {
  if (s.find('/') != std::string::npos || s.ends_with(".yaml") || s.ends_with(".yml")) {
    if (!std::filesystem::exists(s)) throw std::runtime_error("scenario file not found: " + s);
    return s;
  }
  return sim::builtinScenarioPath(s);
}

RunOutcome runScenario(const RunRequest& req) {
  req.validate();
  const auto wall0 = std::chrono::steady_clock::now();
  const sim::Scenario scenario = loadScenarioFor(req.scenario, req.overrides, req.seed);

  const scenes::Estuary estuary = estuaryFor(scenario);
  sim::Simulator sim(scenario);
  const EstimatorConfig estimator_config = estimatorConfigFor(scenario, sim);
  const std::unique_ptr<scenes::EstuaryRenderer> renderer_ptr = cameraRendererFor(scenario, estuary, sim);
  scenes::EstuaryRenderer& renderer = *renderer_ptr;

  std::vector<EstimatorRun> runs;
  for (const auto& name : req.estimators) {
    EstimatorRun r;
    r.odometry = makeEstimator(name, estimator_config);
    r.trajectory.source = name;
    runs.push_back(std::move(r));
  }

  // The sensor log in EuRoC layout (imu0, gps0 extension, cam0 with --frames) plus the raw
  // SiIMU02 bytes and NMEA text, exactly as the HIL bench records them: it replays with
  // `tamar replay DIR/log`.
  std::unique_ptr<hil::Recorder> recorder;
  if (!req.out_dir.empty()) recorder = std::make_unique<hil::Recorder>(req.out_dir / "log");

  eval::Trajectory truth, gps;
  truth.source = "truth";
  gps.source = "gps";
  gps.has_orientation = false;
  std::size_t frames = 0;
  double render_ms_total = 0.0;
  const double duration_s = scenario.duration_s;
  auto last_progress = std::chrono::steady_clock::now();

  while (auto ev = sim.next()) {
    std::visit(Overloaded{
                   [&](const sim::ImuEvent& e) {
                     for (auto& r : runs) r.odometry->addImu(e.sample);
                     if (recorder) {
                       recorder->writeImu(e.sample);
                       const auto bytes = sim::encodeSiimu02(e.raw);
                       recorder->writeRawImu(bytes.data(), bytes.size(), e.sample.t_ns);
                     }
                   },
                   [&](const sim::GpsEvent& e) {
                     eval::StampedPose p;
                     p.t_ns = e.measurement.fix.t_ns;
                     p.p_body_in_world_m = e.measurement.p_measured_in_world_m;
                     gps.poses.push_back(p);
                     for (auto& r : runs) r.odometry->addGps(e.measurement.fix, e.measurement.p_measured_in_world_m);
                     if (recorder) {
                       recorder->writeGps(e.measurement.fix);
                       recorder->writeRawNmea(reinterpret_cast<const std::uint8_t*>(e.nmea.data()), e.nmea.size(),
                                              e.t_arrival_ns);
                     }
                   },
                   [&](const sim::CameraEvent& e) {
                     double render_ms = 0.0;
                     cv::Mat labels;
                     const CameraFrame frame = renderCameraFrame(renderer, e, &render_ms, &labels);
                     render_ms_total += render_ms;
                     truth.poses.push_back(toStamped(e.t_ns, e.T_world_cam));
                     if (recorder && req.log_frames) {
                       recorder->writeFrame(frame);
                       writeLabels(req.out_dir / "log", frame.t_ns, labels);
                     }
                     for (auto& r : runs) {
                       const auto t0 = std::chrono::steady_clock::now();
                       const PoseEstimate pose = r.odometry->addFrame(frame);
                       r.frame_ms.push_back(
                           std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
                       ++r.status_counts[std::string(toString(pose.status))];
                       r.trajectory.poses.push_back(toStamped(pose.t_ns, pose.T_world_cam));
                     }
                     ++frames;
                     if (req.progress && std::chrono::steady_clock::now() - last_progress > std::chrono::seconds(2)) {
                       last_progress = std::chrono::steady_clock::now();
                       const double wall = std::chrono::duration<double>(last_progress - wall0).count();
                       const double sim_t = nsToSeconds(e.t_ns);
                       const double eta = sim_t > 0 ? wall / sim_t * (duration_s - sim_t) : 0.0;
                       std::fprintf(stderr, "\r[%s] frame %zu  t %.1f/%.1f s  distance %.0f m  ETA %.0f s   ",
                                    scenario.name.c_str(), frames, sim_t, duration_s, eval::pathLength(truth), eta);
                     }
                   },
                   [](const auto&) {},
               },
               *ev);
  }
  if (req.progress) std::fprintf(stderr, "\n");
  if (recorder) recorder->finish();
  if (frames < 2) throw std::runtime_error("scenario produced fewer than 2 camera frames");
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  // The outage window, clipped to the run.
  const double out_begin_s = scenario.outage.enabled ? scenario.outage.start_s : duration_s;
  const double out_end_s = scenario.outage.enabled ? std::min(scenario.outage.end_s, duration_s) : duration_s;
  eval::TimeWindow window{secondsToNs(out_begin_s), secondsToNs(out_end_s)};
  const bool have_outage = scenario.outage.enabled && out_end_s > out_begin_s + 1.0;
  const double outage_distance_m = have_outage ? eval::pathLength(eval::cropToWindow(truth, window)) : 0.0;

  nlohmann::json m;
  m["scenario"] = scenario.name;
  m["scenario_file"] = scenario.source;
  m["seed"] = scenario.seed;
  m["frames"] = frames;
  m["duration_s"] = duration_s;
  m["distance_m"] = eval::pathLength(truth);
  m["outage"] = {{"start_s", out_begin_s}, {"end_s", out_end_s}, {"distance_m", outage_distance_m}};
  m["wall_s"] = wall_s;
  m["realtime_factor"] = duration_s / wall_s;
  m["render_ms_mean"] = render_ms_total / static_cast<double>(frames);

  // The floor of the paper's metric: the true camera track scored against the noisy GPS fixes
  // it is compared with. No estimator can do much better than this (the reference is the noise).
  try {
    const auto fr = eval::evaluatePaperMetric(gps, truth, eval::PaperMetricOptions{},
                                              have_outage ? std::optional(window) : std::nullopt);
    m["paper_floor"] = {{"max_m", num(fr.stats.max)}, {"mean_m", num(fr.stats.mean)}, {"rmse_m", num(fr.stats.rmse)}};
  } catch (const std::exception& ex) {
    m["paper_floor"] = {{"error", ex.what()}};
  }

  std::map<std::string, eval::TruthResult> truth_results;
  std::map<std::string, eval::PaperMetricResult> paper_results;
  for (auto& r : runs) {
    const std::string name = r.odometry->name();
    nlohmann::json e;
    e["statuses"] = r.status_counts;
    e["timing"] = {{"median_ms", percentile(r.frame_ms, 0.5)}, {"p99_ms", percentile(r.frame_ms, 0.99)}};
    std::string status = "ok";
    try {
      eval::TruthOptions to;
      to.association.max_diff_s = 1e-3;
      if (have_outage) to.window = window;
      const auto tr = eval::evaluateAgainstTruth(truth, r.trajectory, to);
      e["truth"] = {{"max_m", num(tr.stats.max)},
                    {"rmse_m", num(tr.stats.rmse)},
                    {"mean_m", num(tr.stats.mean)},
                    {"final_m", num(tr.final_error_m)},
                    {"final_pct", num(tr.final_error_pct)},
                    {"distance_m", num(tr.distance_travelled_m)}};
      truth_results.emplace(name, tr);
    } catch (const std::exception& ex) {
      status = std::string("truth evaluation failed: ") + ex.what();
    }
    try {
      eval::PaperMetricOptions po;
      const auto pr = eval::evaluatePaperMetric(gps, r.trajectory, po, have_outage ? std::optional(window) : std::nullopt);
      e["paper"] = {{"max_m", num(pr.stats.max)},
                    {"mean_m", num(pr.stats.mean)},
                    {"rmse_m", num(pr.stats.rmse)},
                    {"median_m", num(pr.stats.median)},
                    {"affine_scale", num(pr.affine_scale)}};
      paper_results.emplace(name, pr);
    } catch (const std::exception& ex) {
      if (status == "ok") status = std::string("paper evaluation failed: ") + ex.what();
    }
    e["status"] = status;
    m["estimators"][name] = e;
  }

  if (!req.out_dir.empty()) {
    std::filesystem::create_directories(req.out_dir);
    eval::writeTum(truth, req.out_dir / "truth.tum");
    eval::writeTum(gps, req.out_dir / "gps.tum");
    for (const auto& r : runs) eval::writeTum(r.trajectory, req.out_dir / (r.odometry->name() + ".tum"));
    std::vector<ReportFigure> figures;
    if (req.plots) {
      const auto cap = eval::probePlotting();
      if (!cap.available) {
        spdlog::warn("plots skipped: {}", cap.detail);
        m["plots"] = "skipped: " + cap.detail;
      } else {
        const scenes::MapImage map = scenes::renderMap(estuary);
        const auto map_png = req.out_dir / "map.png";
        cv::imwrite(map_png.string(), map.bgr);
        eval::MapBackground bg{map_png, map.extent_m.min().x(), map.extent_m.max().x(), map.extent_m.min().y(),
                               map.extent_m.max().y()};
        for (const auto& r : runs) {
          const std::string name = r.odometry->name();
          eval::RunPlotInput in;
          in.title = scenario.name + " - " + name;
          in.background = bg;
          if (auto it = paper_results.find(name); it != paper_results.end()) in.paper = &it->second;
          if (auto it = truth_results.find(name); it != truth_results.end()) in.truth = &it->second;
          try {
            for (const auto& png : eval::plotRun(in, req.out_dir / "plots" / name))
              figures.push_back({name + ": " + png.stem().string(),
                                 std::filesystem::relative(png, req.out_dir).string()});
          } catch (const std::exception& ex) {
            spdlog::warn("plots for {} failed: {}", name, ex.what());
          }
        }
      }
    }
    {
      std::ofstream f(req.out_dir / "metrics.json");
      if (!f) throw std::runtime_error("cannot write " + (req.out_dir / "metrics.json").string());
      f << m.dump(2) << "\n";
    }
    if (req.plots) writeReport(req.out_dir, m, figures);
  }
  RunOutcome out;
  out.metrics = m;
  for (const auto& [name, pr] : paper_results) out.paper_errors_m[name] = pr.error_m;
  return out;
}

}  // namespace tamar::tools
