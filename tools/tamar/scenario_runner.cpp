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
#include "tamar/estimator/dead_reckoning.hpp"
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
  if (name == "deadreckoning") return std::make_unique<DeadReckoning>(config.deadreckoning);
  if (name == "essential5pt") return std::make_unique<peers::PeerOdometry>(peers::PeerMethod::kEssential5pt, config.peers);
  if (name == "opengv2pt") return std::make_unique<peers::PeerOdometry>(peers::PeerMethod::kOpengv2pt, config.peers);
  throw std::invalid_argument("unknown estimator '" + name + "' (known: " + knownEstimatorList() + ")");
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// The world at the boat, from the simulator's truth (100 Hz by default).
struct WorldSample {
  TimeNs t_ns;
  Eigen::Vector2d p_body_m;
  double heading_rad;
  Eigen::Vector2d current_mps, wind_mps, v_water_mps;
  double crab_rad;
};

/// metrics.json `world`: over the outage, speed over ground and crab angle (course minus
/// heading) as 5 s means (windows every second), the mean stream and wind at the boat.
nlohmann::json worldFigures(const std::vector<WorldSample>& w, TimeNs begin_ns, TimeNs end_ns) {
  constexpr TimeNs kWindow = 5 * kNsPerSecond;
  double sog_min = INFINITY, sog_max = -INFINITY, crab_min = INFINITY, crab_max = -INFINITY;
  double current = 0.0, wind = 0.0;
  std::size_t n = 0;
  std::size_t j = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (w[i].t_ns < begin_ns || w[i].t_ns > end_ns) continue;
    current += w[i].current_mps.norm();
    wind += w[i].wind_mps.norm();
    ++n;
    // Windows start on whole seconds after begin.
    if ((w[i].t_ns - begin_ns) % kNsPerSecond >= 10'000'000 || w[i].t_ns + kWindow > end_ns) continue;
    j = std::max(j, i);
    while (j < w.size() && w[j].t_ns < w[i].t_ns + kWindow) ++j;
    if (j >= w.size()) break;
    const Eigen::Vector2d d = w[j].p_body_m - w[i].p_body_m;
    const double dt = nsToSeconds(w[j].t_ns - w[i].t_ns);
    double sx = 0.0, sy = 0.0;
    for (std::size_t k = i; k <= j; ++k) {
      sx += std::cos(w[k].heading_rad);
      sy += std::sin(w[k].heading_rad);
    }
    const double sog = d.norm() / dt;
    sog_min = std::min(sog_min, sog);
    sog_max = std::max(sog_max, sog);
    if (sog < 0.3) continue;  // no course
    const double crab = std::remainder(std::atan2(d.y(), d.x()) - std::atan2(sy, sx), 2.0 * M_PI) * 180.0 / M_PI;
    crab_min = std::min(crab_min, crab);
    crab_max = std::max(crab_max, crab);
  }
  nlohmann::json j_out = {{"sog_min_mps", num(sog_min)},   {"sog_max_mps", num(sog_max)},
                          {"crab_deg_min", num(crab_min)}, {"crab_deg_max", num(crab_max)},
                          {"current_mean_mps", num(n ? current / static_cast<double>(n) : NAN)},
                          {"wind_mean_mps", num(n ? wind / static_cast<double>(n) : NAN)}};
  j_out["sog_ratio"] = num(sog_max / sog_min);
  j_out["crab_range_deg"] = num(crab_max - crab_min);
  return j_out;
}

void writeWorldCsv(const std::vector<WorldSample>& w, const std::filesystem::path& path) {
  std::FILE* f = std::fopen(path.string().c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path.string());
  std::fprintf(f, "# t_ns,x_m,y_m,heading_deg,crab_deg,current_e_mps,current_n_mps,wind_e_mps,wind_n_mps,"
                  "water_e_mps,water_n_mps\n");
  for (const auto& s : w)
    std::fprintf(f, "%lld,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", static_cast<long long>(s.t_ns),
                 s.p_body_m.x(), s.p_body_m.y(), s.heading_rad * 180.0 / M_PI, s.crab_rad * 180.0 / M_PI,
                 s.current_mps.x(), s.current_mps.y(), s.wind_mps.x(), s.wind_mps.y(), s.v_water_mps.x(),
                 s.v_water_mps.y());
  std::fclose(f);
}

}  // namespace

std::vector<std::string> knownEstimators() { return {"paper", "essential5pt", "opengv2pt", "deadreckoning"}; }

std::string knownEstimatorList() {
  std::string s;
  for (const auto& e : knownEstimators()) s += (s.empty() ? "" : ", ") + e;
  return s;
}

void RunRequest::validate() const {
  if (scenario.empty()) throw std::invalid_argument("run: scenario must not be empty");
  if (estimators.empty()) throw std::invalid_argument("run: at least one estimator is needed");
  const auto known = knownEstimators();
  for (const auto& e : estimators)
    if (std::find(known.begin(), known.end(), e) == known.end())
      throw std::invalid_argument("run: unknown estimator '" + e + "' (known: " + knownEstimatorList() + ")");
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
  scenes::EstuaryRenderer renderer(estuary, sim.intrinsics(), scenes::surfaceOf(sim.waves()));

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
  std::vector<WorldSample> world;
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
                     const CameraFrame frame = renderCameraFrame(renderer, e, &render_ms);
                     render_ms_total += render_ms;
                     truth.poses.push_back(toStamped(e.t_ns, e.T_world_cam));
                     if (recorder && req.log_frames) recorder->writeFrame(frame);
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
                   [&](const sim::TruthEvent& e) {
                     const auto& st = e.state;
                     const Eigen::Matrix3d& R = st.T_world_body.linear();
                     world.push_back({st.t_ns, st.T_world_body.translation().head<2>(), std::atan2(R(1, 0), R(0, 0)),
                                      st.current_in_world_mps.head<2>(), st.wind_in_world_mps.head<2>(),
                                      st.v_water_in_world_mps.head<2>(), st.crab_rad});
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
  // The world the outage was sailed in, from the truth (docs/scenarios.md, "The world").
  m["world"] = worldFigures(world, window.begin_ns, window.end_ns);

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

  // What the images earn: dead reckoning's truth error over each other estimator's (> 1: better).
  if (const auto dr = truth_results.find("deadreckoning"); dr != truth_results.end()) {
    for (const auto& [name, tr] : truth_results) {
      if (name == "deadreckoning") continue;
      m["estimators"][name]["vision_gain"] = {{"final", num(dr->second.final_error_m / tr.final_error_m)},
                                              {"rmse", num(dr->second.stats.rmse / tr.stats.rmse)}};
    }
  }

  if (!req.out_dir.empty()) {
    std::filesystem::create_directories(req.out_dir);
    eval::writeTum(truth, req.out_dir / "truth.tum");
    eval::writeTum(gps, req.out_dir / "gps.tum");
    writeWorldCsv(world, req.out_dir / "truth_world.csv");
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
