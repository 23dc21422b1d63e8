#include "scenario_runner.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "estimator_config.hpp"
#include "frame_cache.hpp"
#include "frame_pipeline.hpp"
#include "report.hpp"
#include "report_figures.hpp"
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
#include "tamar/scenes/scene_options.hpp"
#include "tamar/sim/scenario.hpp"
#include "tamar/wire/siimu02.hpp"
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

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// The frame's pixel classes beside its image: DIR/mav0/cam0/labels/<t_ns>.png (docs/rendering.md).
void writeLabels(const std::filesystem::path& log_dir, std::int64_t t_ns, const cv::Mat& labels) {
  const std::filesystem::path dir = log_dir / "mav0/cam0/labels";
  std::filesystem::create_directories(dir);
  const std::filesystem::path p = dir / (std::to_string(t_ns) + ".png");
  if (!cv::imwrite(p.string(), labels)) throw std::runtime_error("run: cannot write '" + p.string() + "'");
}

/// The truth a EuRoC dataset states: the IMU's pose and velocity in the world, the IMU model's biases.
hil::GroundTruthRow groundTruthOf(const sim::BoatState& s, const sim::Simulator& sim) {
  const Eigen::Isometry3d T_body_imu = sim.T_body_imu();
  hil::GroundTruthRow g;
  g.t_ns = s.t_ns;
  const Eigen::Isometry3d T_world_imu = s.T_world_body * T_body_imu;
  g.p_imu_in_world_m = T_world_imu.translation();
  g.q_world_imu = Eigen::Quaterniond(T_world_imu.linear());
  g.v_imu_in_world_mps =
      s.v_body_in_world_mps + s.T_world_body.linear() * s.omega_body_radps.cross(T_body_imu.translation());
  g.gyro_bias_radps = sim.imuModel().gyroBias();
  g.accel_bias_mps2 = sim.imuModel().accelBias();
  return g;
}

}  // namespace


std::unique_ptr<Odometry> makeEstimator(const std::string& name, const EstimatorConfig& config) {
  if (name == "paper") return std::make_unique<VisualOdometry>(config.paper);
  if (name == "deadreckoning") return std::make_unique<DeadReckoning>(config.deadreckoning);
  if (name == "essential5pt") return std::make_unique<peers::PeerOdometry>(peers::PeerMethod::kEssential5pt, config.peers);
  if (name == "opengv2pt") return std::make_unique<peers::PeerOdometry>(peers::PeerMethod::kOpengv2pt, config.peers);
  throw std::invalid_argument("unknown estimator '" + name + "' (known: " + knownEstimatorList() + ")");
}

namespace {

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

std::filesystem::path defaultRunDir(const std::filesystem::path& root, const std::string& scenario, std::uint64_t seed) {
  for (int n = 1;; ++n) {
    const auto d = root / (scenario + "-s" + std::to_string(seed) + "-" + std::to_string(n));
    if (!std::filesystem::exists(d)) return d;
  }
}

std::vector<std::string> knownEstimators() { return {"paper", "essential5pt", "opengv2pt", "deadreckoning"}; }

std::string knownEstimatorList() {
  std::string s;
  for (const auto& e : knownEstimators()) s += (s.empty() ? "" : ", ") + e;
  return s;
}

void RunRequest::validate() const {
  if (scenario.empty()) throw std::invalid_argument("run: scenario must not be empty");
  if (estimators.empty()) throw std::invalid_argument("run: at least one estimator is needed");
  if (render_ahead < 1 || render_ahead > 256) throw std::invalid_argument("run: render_ahead must be in [1, 256]");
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

namespace {

/// The scenario's estuary, generated on first use by whichever thread needs it first (the
/// renderer, or the report's map); a run whose frames all come from the cache needs none.
class LazyEstuary {
 public:
  explicit LazyEstuary(const sim::Scenario& scenario) : scenario_(scenario) {}
  const scenes::Estuary& get() {
    std::call_once(once_, [&] { estuary_ = std::make_unique<scenes::Estuary>(estuaryFor(scenario_)); });
    return *estuary_;
  }

 private:
  const sim::Scenario& scenario_;
  std::once_flag once_;
  std::unique_ptr<scenes::Estuary> estuary_;
};

/// An event on its way to the estimators, with what had to be read off the simulator when it
/// was emitted (the simulator runs ahead of the estimators in a pipelined run).
/// metrics.json `frame_cache`: what the cache did in this run and how big it is; also logged.
nlohmann::json frameCacheReport(const FrameCache& cache) {
  const FrameCacheStats& s = cache.stats();
  const std::uint64_t key_bytes = FrameCache::sizeBytes(cache.dir());
  const std::uint64_t all_bytes = FrameCache::sizeBytes(cache.root());
  spdlog::info("frame cache {}: {} frames from the cache, {} rendered into it ({} corrupt, {} stale entries replaced); "
               "{:.1f} MB for this scenario, {:.1f} MB in all",
               cache.root().string(), s.hits, s.writes, s.corrupt, s.stale, static_cast<double>(key_bytes) / 1e6,
               static_cast<double>(all_bytes) / 1e6);
  return {{"dir", cache.root().string()}, {"key", cache.key().hex},     {"enabled", cache.enabled()},
          {"hits", s.hits},               {"misses", s.misses()},       {"absent", s.absent},
          {"corrupt", s.corrupt},         {"stale", s.stale},           {"no_labels", s.no_labels},
          {"writes", s.writes},           {"write_failures", s.write_failures}, {"bytes_written", s.bytes_written},
          {"key_bytes", key_bytes},       {"size_bytes", all_bytes}};
}

struct PendingEvent {
  sim::SimEvent event;
  hil::GroundTruthRow truth;  ///< TruthEvent with a recorder only
};

}  // namespace

RunOutcome runScenario(const RunRequest& req) {
  req.validate();
  const auto wall0 = std::chrono::steady_clock::now();
  const sim::Scenario scenario = loadScenarioFor(req.scenario, req.overrides, req.seed);
  // The scene section is checked here; the estuary itself is generated when first needed.
  scenes::loadSceneOptions(scenario.scene, scenario.source);
  LazyEstuary estuary(scenario);
  sim::Simulator sim(scenario);
  const EstimatorConfig estimator_config = estimatorConfigFor(scenario, sim);

  std::unique_ptr<FrameCache> cache;
  if (!req.frame_cache.empty())
    cache = std::make_unique<FrameCache>(req.frame_cache, frameCacheKeyFor(req.scenario, req.overrides, req.seed));
  FrameProducer::Options producer_options;
  producer_options.threaded = req.pipeline;
  producer_options.max_ahead = req.pipeline ? req.render_ahead : 1;
  producer_options.labels = req.log_frames;
  // Made (and used) only in the thread that renders: VTK/OSMesa contexts are not shared between threads.
  auto producer = std::make_unique<FrameProducer>(
      [&] { return cameraRendererFor(scenario, estuary.get(), sim); }, cache.get(), producer_options);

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
  std::filesystem::path out_dir = req.out_dir;
  if (out_dir.empty() && !req.out_root.empty()) out_dir = defaultRunDir(req.out_root, scenario.name, scenario.seed);
  // ... and a dataset EuRoC readers accept: sensor.yaml with its noise model, ground truth, the
  // Kalibr files, and the estimators' tuning, so that `tamar replay --calib` needs no scenario.
  std::unique_ptr<hil::Recorder> recorder;
  if (!out_dir.empty()) {
    recorder = std::make_unique<hil::Recorder>(out_dir / "log");
    recorder->setWorldOrigin(scenario.origin);
    recorder->writeCalibration(sim.intrinsics(), scenario.camera.timing.rate_hz, sim.T_body_cam(), sim.T_body_imu(),
                               imuNoiseOf(scenario));
    recorder->writeEstimatorOptions(YAML::Dump(scenario.estimator));
  }
  // Sample frames for the report: the few frames up to the outage start and to its end.
  const bool figures = !out_dir.empty() && req.plots;
  FrameHistory history(figures ? static_cast<std::size_t>(estimator_config.paper.tracker.max_track_frames) : 0);
  std::vector<SampleFrames> samples;
  const TimeNs outage_start_ns = scenario.outage.enabled ? secondsToNs(scenario.outage.start_s) : -1;
  const TimeNs outage_end_ns = scenario.outage.enabled ? secondsToNs(scenario.outage.end_s) : -1;

  eval::Trajectory truth, gps, gps_received;  // every epoch's measurement; the fixes the estimators could use
  truth.source = "truth";
  gps.source = "gps";
  gps.has_orientation = false;
  gps_received.source = "gps_received";
  gps_received.has_orientation = false;
  std::vector<WorldSample> world;
  std::size_t frames = 0;
  double render_ms_total = 0.0;
  const double duration_s = scenario.duration_s;
  auto last_progress = std::chrono::steady_clock::now();

  // The simulator runs ahead until the renderer has max_ahead frames in hand (one in the serial
  // order); the estimators take the events in the simulator's order, each frame when it is ready.
  std::deque<PendingEvent> pending;
  bool sim_done = false;
  const auto advance = [&] {
    auto ev = sim.next();
    if (!ev) {
      sim_done = true;
      return;
    }
    PendingEvent p{std::move(*ev), {}};
    if (const auto* t = std::get_if<sim::TruthEvent>(&p.event); t && recorder) p.truth = groundTruthOf(t->state, sim);
    if (const auto* c = std::get_if<sim::CameraEvent>(&p.event)) producer->submit(*c);
    pending.push_back(std::move(p));
  };
  for (;;) {
    while (!sim_done && !producer->full()) advance();
    if (pending.empty()) break;
    const PendingEvent p = std::move(pending.front());
    pending.pop_front();
    std::visit(Overloaded{
                   [&](const sim::ImuEvent& e) {
                     for (auto& r : runs) r.odometry->addImu(e.sample);
                     if (recorder) {
                       recorder->writeImu(e.sample);
                       const auto bytes = wire::encodeSiimu02(e.raw);
                       recorder->writeRawImu(bytes.data(), bytes.size(), e.sample.t_ns);
                     }
                   },
                   [&](const sim::GpsEvent& e) {
                     eval::StampedPose p;
                     p.t_ns = e.measurement.fix.t_ns;
                     p.p_body_in_world_m = e.measurement.p_measured_in_world_m;
                     gps.poses.push_back(p);
                     // The estimators drop fixes the receiver marks invalid (the scheduled outage,
                     // random dropouts): FrontEnd::addGps.
                     if (e.measurement.fix.fix_valid) gps_received.poses.push_back(p);
                     for (auto& r : runs) r.odometry->addGps(e.measurement.fix, e.measurement.p_measured_in_world_m);
                     if (recorder) {
                       recorder->writeGps(e.measurement.fix);
                       recorder->writeRawNmea(reinterpret_cast<const std::uint8_t*>(e.nmea.data()), e.nmea.size(),
                                              e.t_arrival_ns);
                     }
                   },
                   [&](const sim::TruthEvent& e) {
                     if (recorder) recorder->writeGroundTruth(p.truth);
                     const auto& st = e.state;
                     const Eigen::Matrix3d& R = st.T_world_body.linear();
                     world.push_back({st.t_ns, st.T_world_body.translation().head<2>(), std::atan2(R(1, 0), R(0, 0)),
                                      st.current_in_world_mps.head<2>(), st.wind_in_world_mps.head<2>(),
                                      st.v_water_in_world_mps.head<2>(), st.crab_rad});
                   },
                   [&](const sim::CameraEvent& e) {
                     ProducedFrame produced = producer->take();
                     const CameraFrame& frame = produced.frame;
                     render_ms_total += produced.render_ms;
                     if (figures && outage_start_ns >= 0) {
                       history.push(frame, e.T_world_cam.linear());
                       if (samples.empty() && e.t_ns >= outage_start_ns)
                         samples.push_back(history.snapshot("outage_start", "GPS lost"));
                       if (e.t_ns <= outage_end_ns && !samples.empty()) {
                         if (samples.size() < 2) samples.push_back({});
                         samples[1] = history.snapshot("outage_end", "last frame of the outage");
                       }
                     }
                     truth.poses.push_back(toStamped(e.t_ns, e.T_world_cam));
                     if (recorder && req.log_frames) {
                       recorder->writeFrame(frame);
                       writeLabels(out_dir / "log", frame.t_ns, produced.labels);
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
               p.event);
  }
  if (req.progress) std::fprintf(stderr, "\n");
  const FrameProducerStats produced = producer->stats();
  producer.reset();  // the render thread ends here, with its renderer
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
  // How the frames were made (not results: they are the same either way).
  m["pipeline"] = {{"threaded", producer_options.threaded},
                   {"render_ahead_frames", producer_options.max_ahead},
                   {"frames_rendered", produced.rendered},
                   {"frames_from_cache", produced.cached},
                   {"catch_up_renders", produced.catch_up},
                   {"estimators_waited_s", produced.wait_ms / 1000.0}};
  if (cache) m["frame_cache"] = frameCacheReport(*cache);
  // The world the outage was sailed in, from the truth (docs/scenarios.md, "The world").
  m["world"] = worldFigures(world, window.begin_ns, window.end_ns);

  // The floor of the paper's metric: the true camera track scored against the noisy GPS fixes
  // it is compared with. No estimator can do much better than this (the reference is the noise).
  std::optional<eval::PaperMetricResult> floor_result;
  try {
    const auto& fr = floor_result.emplace(eval::evaluatePaperMetric(
        gps, truth, eval::PaperMetricOptions{}, have_outage ? std::optional(window) : std::nullopt));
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
    if (const auto* peer = dynamic_cast<const peers::PeerOdometry*>(r.odometry.get())) {
      // The peers' map: keyframes, points, losses and the similarity scale (docs/peers.md).
      const peers::PeerStats ps = peer->stats();
      e["map"] = {{"keyframes", ps.keyframes},       {"map_points", ps.map_points},
                  {"map_points_created", ps.map_points_created}, {"map_losses", ps.map_losses},
                  {"registrations", ps.registrations}, {"scale", num(ps.scale)},
                  {"vo_statuses", ps.vo_statuses}};
    }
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
      e["paper_metric"] = {{"max_m", num(pr.stats.max)},
                    {"mean_m", num(pr.stats.mean)},
                    {"rmse_m", num(pr.stats.rmse)},
                    {"median_m", num(pr.stats.median)},
                    {"affine_scale", num(pr.affine_scale)}};
      paper_results.emplace(name, pr);
    } catch (const std::exception& ex) {
      if (status == "ok") status = std::string("paper evaluation failed: ") + ex.what();
    }
    e["status"] = status;
    e["health"] = assessHealth(e);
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

  if (!out_dir.empty()) {
    std::filesystem::create_directories(out_dir);
    eval::writeTum(truth, out_dir / "truth.tum");
    eval::writeTum(gps, out_dir / "gps.tum");
    eval::writeTum(gps_received, out_dir / "gps_received.tum");
    writeWorldCsv(world, out_dir / "truth_world.csv");
    for (const auto& r : runs) eval::writeTum(r.trajectory, out_dir / (r.odometry->name() + ".tum"));
    RunFigureInput fig;
    if (figures) {
      const scenes::MapImage map = scenes::renderMap(estuary.get());
      cv::imwrite((out_dir / "map.png").string(), map.bgr);
      fig.background = eval::MapBackground{out_dir / "map.png", map.extent_m.min().x(), map.extent_m.max().x(),
                                           map.extent_m.min().y(), map.extent_m.max().y()};
      m["map"] = {{"image", "map.png"},
                  {"x_min_m", map.extent_m.min().x()},
                  {"x_max_m", map.extent_m.max().x()},
                  {"y_min_m", map.extent_m.min().y()},
                  {"y_max_m", map.extent_m.max().y()}};
    }
    m["route_enu_m"] = nlohmann::json::array();
    for (const auto& w : scenario.route.waypoints_enu_m) m["route_enu_m"].push_back({w.x(), w.y()});
    const auto write_metrics = [&] {
      std::ofstream f(out_dir / "metrics.json");
      if (!f) throw std::runtime_error("cannot write " + (out_dir / "metrics.json").string());
      f << m.dump(2) << "\n";
    };
    write_metrics();  // the overview plots read it
    if (figures) {
      fig.out_dir = out_dir;
      fig.title = scenario.name;
      for (const auto& r : runs) fig.estimators.push_back(r.odometry->name());
      for (const auto& [name, tr] : truth_results) fig.truth[name] = &tr;
      for (const auto& [name, pr] : paper_results) fig.paper[name] = &pr;
      if (floor_result) fig.paper_floor = &*floor_result;
      fig.samples = samples;
      fig.features = {estimator_config.paper.camera, estimator_config.paper.tracker,
                      estimator_config.paper.water_mask_below_horizon_deg};
      const RunReport report = drawRunFigures(fig, m);
      if (!report.plots_note.empty()) {
        m["plots"] = report.plots_note;
        write_metrics();
      }
      writeReport(out_dir, report);
    }
  }
  RunOutcome out;
  out.metrics = m;
  out.out_dir = out_dir;
  for (const auto& [name, pr] : paper_results) out.paper_errors_m[name] = pr.error_m;
  return out;
}

}  // namespace tamar::tools
