#include "scenario_runner.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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
#include "tamar/estimator/percentile.hpp"
#include "tamar/hil/dispatcher.hpp"
#include "tamar/eval/io.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/eval/metrics.hpp"
#include "tamar/eval/paper_metric.hpp"
#include "tamar/eval/plots.hpp"
#include "tamar/eval/statistics.hpp"
#include "tamar/ours/tamar_odometry.hpp"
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

void RunRequest::validate() const {
  if (scenario.empty()) throw std::invalid_argument("run: scenario must not be empty");
  if (estimators.empty()) throw std::invalid_argument("run: at least one estimator is needed");
  if (render_ahead < 1 || render_ahead > 256) throw std::invalid_argument("run: render_ahead must be in [1, 256]");
  if (draw_threads < 0 || draw_threads > 16) throw std::invalid_argument("run: draw_threads must be in [0, 16]");
  for (const auto& e : estimators) requireKnownEstimator(e, "run: ");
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

/// An event on its way to the estimators, with what had to be read off the simulator when it
/// was emitted (the simulator runs ahead of the estimators in a pipelined run).
struct PendingEvent {
  sim::SimEvent event;
  hil::GroundTruthRow truth;  ///< TruthEvent with a recorder only
};

/// The run folder's EuRoC log (`out_dir`/log), a dataset EuRoC readers accept: sensor.yaml with
/// its noise model, ground truth, the Kalibr files, and the estimators' tuning, so that
/// `tamar replay --calib` needs no scenario. Null without a run folder.
std::unique_ptr<hil::Recorder> openRunLog(const std::filesystem::path& out_dir, const sim::Scenario& scenario,
                                          const sim::Simulator& sim) {
  if (out_dir.empty()) return nullptr;
  auto recorder = std::make_unique<hil::Recorder>(out_dir / "log");
  recorder->setWorldOrigin(scenario.origin);
  recorder->writeCalibration(sim.intrinsics(), scenario.camera.timing.rate_hz, sim.T_body_cam(), sim.T_body_imu(),
                             imuNoiseOf(scenario));
  recorder->writeEstimatorOptions(YAML::Dump(scenario.estimator));
  return recorder;
}

/// What the run saw beside the estimators: truth, GPS, the world at the boat, sample frames.
struct RunRecord {
  eval::Trajectory truth, gps, gps_received;  ///< every epoch's measurement; the fixes the estimators could use
  std::vector<WorldSample> world;
  std::vector<SampleFrames> samples;          ///< the report's frames at the outage start and end
  std::size_t frames = 0;
  double render_ms_total = 0.0;
  RunRecord() {
    truth.source = "truth";
    gps.source = "gps";
    gps.has_orientation = false;
    gps_received.source = "gps_received";
    gps_received.has_orientation = false;
  }
};

/// The event loop of a run: the simulator runs ahead until the renderer has max_ahead frames in
/// hand (one in the serial order); the estimators take the events in the simulator's order, each
/// frame when it is ready, through the one dispatcher (hil/dispatcher.hpp).
class RunFeeder {
 public:
  RunFeeder(const RunRequest& req, const sim::Scenario& scenario, sim::Simulator& sim, FrameProducer& producer,
            hil::EventDispatcher& dispatcher, hil::Recorder* recorder, const std::filesystem::path& out_dir,
            std::size_t history_frames, std::chrono::steady_clock::time_point wall0)
      : req_(req), scenario_(scenario), sim_(sim), producer_(producer), dispatcher_(dispatcher), recorder_(recorder),
        out_dir_(out_dir), history_(history_frames), sample_frames_(history_frames > 0 && scenario.outage.enabled),
        outage_start_ns_(scenario.outage.enabled ? secondsToNs(scenario.outage.start_s) : -1),
        outage_end_ns_(scenario.outage.enabled ? secondsToNs(scenario.outage.end_s) : -1), wall0_(wall0),
        last_progress_(std::chrono::steady_clock::now()) {}

  /// Runs the scenario to its end.
  RunRecord run() {
    for (;;) {
      while (!sim_done_ && !producer_.full()) advance();
      if (pending_.empty()) break;
      const PendingEvent p = std::move(pending_.front());
      pending_.pop_front();
      std::visit(Overloaded{
                     [&](const sim::ImuEvent& e) { onImu(e); },
                     [&](const sim::GpsEvent& e) { onGps(e); },
                     [&](const sim::TruthEvent& e) { onTruth(e, p.truth); },
                     [&](const sim::CameraEvent& e) { onCamera(e); },
                     [](const auto&) {},
                 },
                 p.event);
    }
    if (req_.progress) std::fprintf(stderr, "\n");
    return std::move(record_);
  }

 private:
  void advance() {
    auto ev = sim_.next();
    if (!ev) {
      sim_done_ = true;
      return;
    }
    PendingEvent p{std::move(*ev), {}};
    if (const auto* t = std::get_if<sim::TruthEvent>(&p.event); t && recorder_) p.truth = groundTruthOf(t->state, sim_);
    if (const auto* c = std::get_if<sim::CameraEvent>(&p.event)) producer_.submit(*c);
    pending_.push_back(std::move(p));
  }

  void onImu(const sim::ImuEvent& e) {
    dispatcher_.imu(e.sample);
    if (recorder_) {
      const auto bytes = wire::encodeSiimu02(e.raw);
      recorder_->writeRawImu(bytes.data(), bytes.size(), e.sample.t_ns);
    }
  }

  void onGps(const sim::GpsEvent& e) {
    eval::StampedPose p;
    p.t_ns = e.measurement.fix.t_ns;
    p.p_body_in_world_m = e.measurement.p_measured_in_world_m;
    record_.gps.poses.push_back(p);
    // The estimators drop fixes the receiver marks invalid (the scheduled outage, random
    // dropouts): FrontEnd::addGps.
    if (e.measurement.fix.fix_valid) record_.gps_received.poses.push_back(p);
    dispatcher_.gps(e.measurement.fix, e.measurement.p_measured_in_world_m);
    if (recorder_)
      recorder_->writeRawNmea(reinterpret_cast<const std::uint8_t*>(e.nmea.data()), e.nmea.size(), e.t_arrival_ns);
  }

  void onTruth(const sim::TruthEvent& e, const hil::GroundTruthRow& truth) {
    if (recorder_) recorder_->writeGroundTruth(truth);
    const auto& st = e.state;
    const Eigen::Matrix3d& R = st.T_world_body.linear();
    record_.world.push_back({st.t_ns, st.T_world_body.translation().head<2>(), std::atan2(R(1, 0), R(0, 0)),
                             st.current_in_world_mps.head<2>(), st.wind_in_world_mps.head<2>(),
                             st.v_water_in_world_mps.head<2>(), st.crab_rad});
  }

  void onCamera(const sim::CameraEvent& e) {
    ProducedFrame produced = producer_.take();
    const CameraFrame& frame = produced.frame;
    record_.render_ms_total += produced.render_ms;
    if (sample_frames_) keepSampleFrames(e, frame);
    record_.truth.poses.push_back(eval::stampedPose(e.t_ns, e.T_world_cam));
    if (recorder_ && req_.log_frames) writeLabels(out_dir_ / "log", frame.t_ns, produced.labels);
    dispatcher_.frame(frame);
    ++record_.frames;
    if (req_.progress) printProgress(e.t_ns);
  }

  /// The report's sample frames: the few frames up to the outage start and to its end.
  void keepSampleFrames(const sim::CameraEvent& e, const CameraFrame& frame) {
    auto& samples = record_.samples;
    history_.push(frame, e.T_world_cam.linear());
    if (samples.empty() && e.t_ns >= outage_start_ns_) samples.push_back(history_.snapshot("outage_start", "GPS lost"));
    if (e.t_ns <= outage_end_ns_ && !samples.empty()) {
      if (samples.size() < 2) samples.push_back({});
      samples[1] = history_.snapshot("outage_end", "last frame of the outage");
    }
  }

  void printProgress(TimeNs t_ns) {
    if (std::chrono::steady_clock::now() - last_progress_ <= std::chrono::seconds(2)) return;
    last_progress_ = std::chrono::steady_clock::now();
    const double wall = std::chrono::duration<double>(last_progress_ - wall0_).count();
    const double sim_t = nsToSeconds(t_ns);
    const double duration_s = scenario_.duration_s;
    const double eta = sim_t > 0 ? wall / sim_t * (duration_s - sim_t) : 0.0;
    std::fprintf(stderr, "\r[%s] frame %zu  t %.1f/%.1f s  distance %.0f m  ETA %.0f s   ", scenario_.name.c_str(),
                 record_.frames, sim_t, duration_s, eval::pathLength(record_.truth), eta);
  }

  const RunRequest& req_;
  const sim::Scenario& scenario_;
  sim::Simulator& sim_;
  FrameProducer& producer_;
  hil::EventDispatcher& dispatcher_;
  hil::Recorder* recorder_;
  std::filesystem::path out_dir_;
  FrameHistory history_;
  bool sample_frames_;
  TimeNs outage_start_ns_, outage_end_ns_;
  std::chrono::steady_clock::time_point wall0_, last_progress_;
  std::deque<PendingEvent> pending_;
  bool sim_done_ = false;
  RunRecord record_;
};

/// The outage window clipped to the run, and whether it is long enough to score.
struct OutageWindow {
  double begin_s, end_s;
  eval::TimeWindow window;
  bool have_outage;
  std::optional<eval::TimeWindow> scored() const { return have_outage ? std::optional(window) : std::nullopt; }
};

OutageWindow outageWindowOf(const sim::Scenario& scenario) {
  const double duration_s = scenario.duration_s;
  OutageWindow o;
  o.begin_s = scenario.outage.enabled ? scenario.outage.start_s : duration_s;
  o.end_s = scenario.outage.enabled ? std::min(scenario.outage.end_s, duration_s) : duration_s;
  o.window = eval::TimeWindow{secondsToNs(o.begin_s), secondsToNs(o.end_s)};
  o.have_outage = scenario.outage.enabled && o.end_s > o.begin_s + 1.0;
  return o;
}

/// metrics.json's run-level part: the scenario, frames, timing, the pipeline, the world.
nlohmann::json runFigures(const sim::Scenario& scenario, const RunRecord& rec, const OutageWindow& outage, double wall_s,
                          const FrameProducer::Options& producer_options, int draw_threads,
                          const FrameProducerStats& produced) {
  const double duration_s = scenario.duration_s;
  const double outage_distance_m =
      outage.have_outage ? eval::pathLength(eval::cropToWindow(rec.truth, outage.window)) : 0.0;
  nlohmann::json m;
  m["scenario"] = scenario.name;
  m["scenario_file"] = scenario.source;
  m["seed"] = scenario.seed;
  m["frames"] = rec.frames;
  m["duration_s"] = duration_s;
  m["distance_m"] = eval::pathLength(rec.truth);
  m["outage"] = {{"start_s", outage.begin_s}, {"end_s", outage.end_s}, {"distance_m", outage_distance_m}};
  m["wall_s"] = wall_s;
  m["realtime_factor"] = duration_s / wall_s;
  m["render_ms_mean"] = rec.render_ms_total / static_cast<double>(rec.frames);
  // How the frames were made (not results: they are the same either way).
  const char* lp_threads = std::getenv("LP_NUM_THREADS");  // configureRasteriserThreads, main()
  m["pipeline"] = {{"threaded", producer_options.threaded},
                   {"render_ahead_frames", producer_options.max_ahead},
                   {"draw_threads", draw_threads},
                   {"rasteriser_threads", lp_threads ? lp_threads : "Mesa's default"},
                   {"frames_rendered", produced.rendered},
                   {"frames_from_cache", produced.cached},
                   {"catch_up_renders", produced.catch_up},
                   {"estimators_waited_s", produced.wait_ms / 1000.0}};
  // The world the outage was sailed in, from the truth (docs/scenarios.md, "The world").
  m["world"] = worldFigures(rec.world, outage.window.begin_ns, outage.window.end_ns);
  return m;
}

/// Every estimator scored against truth and against GPS (the paper's metric), with the figures'
/// inputs kept.
struct Scores {
  std::map<std::string, eval::TruthResult> truth;
  std::map<std::string, eval::PaperMetricResult> paper;
  std::optional<eval::PaperMetricResult> paper_floor;
};

/// metrics.json `estimators.NAME`: statuses, timing, the peers' map, the two scores, health.
nlohmann::json scoreEstimator(const hil::EstimatorFeed& feed, const eval::Trajectory& trajectory, const RunRecord& rec,
                              const OutageWindow& outage, Scores& scores) {
  const std::string name = feed.odometry->name();
  nlohmann::json e;
  e["statuses"] = feed.status_counts;
  e["timing"] = {{"median_ms", percentile(feed.frame_ms, 0.5, std::nan(""))},
                 {"p99_ms", percentile(feed.frame_ms, 0.99, std::nan(""))}};
  if (const auto* peer = dynamic_cast<const peers::PeerOdometry*>(feed.odometry)) {
    // The peers' map: keyframes, points, losses and the similarity scale (docs/peers.md).
    const peers::PeerStats ps = peer->stats();
    e["map"] = {{"keyframes", ps.keyframes},       {"map_points", ps.map_points},
                {"map_points_created", ps.map_points_created}, {"far_points", ps.far_points},
                {"map_losses", ps.map_losses}, {"maps_discarded", ps.maps_discarded},
                {"registrations", ps.registrations}, {"scale", num(ps.scale)},
                {"vo_statuses", ps.vo_statuses}};
  }
  if (const auto* ours = dynamic_cast<const ours::TamarOdometry*>(feed.odometry)) {
    // tamar's map and its information budget: how much of the answer came from the images.
    const ours::TamarStats ts = ours->stats();
    e["map"] = {{"keyframes", ts.keyframes},
                {"map_points", ts.map_points},
                {"map_points_created", ts.map_points_created},
                {"map_losses", ts.map_losses},
                {"registrations", ts.registrations},
                {"yaw_correction_deg", num(ts.yaw_correction_deg)},
                {"gyro_bias_cam_radps", {num(ts.gyro_bias_cam_radps.x()), num(ts.gyro_bias_cam_radps.y()),
                                         num(ts.gyro_bias_cam_radps.z())}}};
    e["information"] = {{"outage_keyframes", ts.budget_keyframes},
                        {"along_images_share", num(ts.along_images_share)},
                        {"cross_images_share", num(ts.cross_images_share)},
                        {"heading_images_share", num(ts.heading_images_share)},
                        {"outage_frames", ts.outage_frames},
                        {"outage_frames_from_map", ts.outage_frames_from_map}};
  }
  std::string status = "ok";
  try {
    eval::TruthOptions to;
    to.association.max_diff_s = 1e-3;
    if (outage.have_outage) to.window = outage.window;
    const auto tr = eval::evaluateAgainstTruth(rec.truth, trajectory, to);
    e["truth"] = {{"max_m", num(tr.stats.max)},
                  {"rmse_m", num(tr.stats.rmse)},
                  {"mean_m", num(tr.stats.mean)},
                  {"final_m", num(tr.final_error_m)},
                  {"final_pct", num(tr.final_error_pct)},
                  {"distance_m", num(tr.distance_travelled_m)}};
    scores.truth.emplace(name, tr);
  } catch (const std::exception& ex) {
    status = std::string("truth evaluation failed: ") + ex.what();
  }
  try {
    eval::PaperMetricOptions po;
    const auto pr = eval::evaluatePaperMetric(rec.gps, trajectory, po, outage.scored());
    e["paper_metric"] = {{"max_m", num(pr.stats.max)},
                         {"mean_m", num(pr.stats.mean)},
                         {"rmse_m", num(pr.stats.rmse)},
                         {"median_m", num(pr.stats.median)},
                         {"affine_scale", num(pr.affine_scale)}};
    scores.paper.emplace(name, pr);
  } catch (const std::exception& ex) {
    if (status == "ok") status = std::string("paper evaluation failed: ") + ex.what();
  }
  e["status"] = status;
  e["health"] = assessHealth(e);
  return e;
}

/// Scores every estimator into `m`: the paper metric's floor (the true camera track against the
/// noisy GPS fixes: no estimator can do much better), each estimator, and what the images earn
/// (the baseline's truth error over each other estimator's, > 1: better).
Scores scoreEstimators(const std::vector<hil::EstimatorFeed>& feeds, const std::vector<eval::Trajectory>& trajectories,
                       const RunRecord& rec, const OutageWindow& outage, nlohmann::json& m) {
  Scores scores;
  try {
    const auto& fr = scores.paper_floor.emplace(
        eval::evaluatePaperMetric(rec.gps, rec.truth, eval::PaperMetricOptions{}, outage.scored()));
    m["paper_floor"] = {{"max_m", num(fr.stats.max)}, {"mean_m", num(fr.stats.mean)}, {"rmse_m", num(fr.stats.rmse)}};
  } catch (const std::exception& ex) {
    m["paper_floor"] = {{"error", ex.what()}};
  }
  for (std::size_t i = 0; i < feeds.size(); ++i)
    m["estimators"][feeds[i].odometry->name()] = scoreEstimator(feeds[i], trajectories[i], rec, outage, scores);
  if (const auto dr = scores.truth.find(baselineEstimator()); dr != scores.truth.end()) {
    for (const auto& [name, tr] : scores.truth) {
      if (name == baselineEstimator()) continue;
      m["estimators"][name]["vision_gain"] = {{"final", num(dr->second.final_error_m / tr.final_error_m)},
                                              {"rmse", num(dr->second.stats.rmse / tr.stats.rmse)}};
    }
  }
  return scores;
}

/// map.png under the run folder and metrics.json `map`; the figures' background.
eval::MapBackground writeMap(const std::filesystem::path& out_dir, LazyEstuary& estuary, nlohmann::json& m) {
  const scenes::MapImage map = scenes::renderMap(estuary.get());
  cv::imwrite((out_dir / "map.png").string(), map.bgr);
  m["map"] = {{"image", "map.png"},
              {"x_min_m", map.extent_m.min().x()},
              {"x_max_m", map.extent_m.max().x()},
              {"y_min_m", map.extent_m.min().y()},
              {"y_max_m", map.extent_m.max().y()}};
  return eval::MapBackground{out_dir / "map.png", map.extent_m.min().x(), map.extent_m.max().x(),
                             map.extent_m.min().y(), map.extent_m.max().y()};
}

void writeMetrics(const std::filesystem::path& out_dir, const nlohmann::json& m) {
  std::ofstream f(out_dir / "metrics.json");
  if (!f) throw std::runtime_error("cannot write " + (out_dir / "metrics.json").string());
  f << m.dump(2) << "\n";
}

/// Everything the run folder holds beside the log: trajectories, the world, metrics.json and,
/// with figures, the map, the plots and report.html.
struct RunFolder {
  const std::filesystem::path& out_dir;
  const sim::Scenario& scenario;
  const EstimatorConfig& config;
  bool figures;
};

void writeRunFolder(const RunFolder& f, const RunRecord& rec, const std::vector<eval::Trajectory>& trajectories,
                    const Scores& scores, LazyEstuary& estuary, nlohmann::json& m) {
  std::filesystem::create_directories(f.out_dir);
  eval::writeTum(rec.truth, f.out_dir / "truth.tum");
  eval::writeTum(rec.gps, f.out_dir / "gps.tum");
  eval::writeTum(rec.gps_received, f.out_dir / "gps_received.tum");
  writeWorldCsv(rec.world, f.out_dir / "truth_world.csv");
  for (const auto& t : trajectories) eval::writeTum(t, f.out_dir / (t.source + ".tum"));
  RunFigureInput fig;
  if (f.figures) fig.background = writeMap(f.out_dir, estuary, m);
  m["route_enu_m"] = nlohmann::json::array();
  for (const auto& w : f.scenario.route.waypoints_enu_m) m["route_enu_m"].push_back({w.x(), w.y()});
  writeMetrics(f.out_dir, m);  // the overview plots read it
  if (!f.figures) return;
  fig.out_dir = f.out_dir;
  fig.title = f.scenario.name;
  for (const auto& t : trajectories) fig.estimators.push_back(t.source);
  for (const auto& [name, tr] : scores.truth) fig.truth[name] = &tr;
  for (const auto& [name, pr] : scores.paper) fig.paper[name] = &pr;
  if (scores.paper_floor) fig.paper_floor = &*scores.paper_floor;
  fig.samples = rec.samples;
  fig.features = {f.config.paper.camera, f.config.paper.tracker, f.config.paper.water_mask_below_horizon_deg};
  const RunReport report = drawRunFigures(fig, m);
  if (!report.plots_note.empty()) {
    m["plots"] = report.plots_note;
    writeMetrics(f.out_dir, m);
  }
  writeReport(f.out_dir, report);
}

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
      [&] { return cameraRendererFor(scenario, estuary.get(), sim, req.pipeline ? req.draw_threads : 0); }, cache.get(),
      producer_options);

  TrackSharing sharing;
  std::vector<std::unique_ptr<Odometry>> estimators;
  std::vector<Odometry*> fed;
  for (const auto& name : req.estimators) {
    estimators.push_back(makeEstimator(name, estimator_config, req.share_tracks ? &sharing : nullptr));
    fed.push_back(estimators.back().get());
  }
  // The run folder: the trajectories, metrics and report ...
  std::filesystem::path out_dir = req.out_dir;
  if (out_dir.empty() && !req.out_root.empty()) out_dir = defaultRunDir(req.out_root, scenario.name, scenario.seed);
  // ... and the log.
  const std::unique_ptr<hil::Recorder> recorder = openRunLog(out_dir, scenario, sim);
  const bool figures = !out_dir.empty() && req.plots;
  hil::EventDispatcher::Options dispatch_options;
  dispatch_options.record_frames = req.log_frames;
  hil::EventDispatcher dispatcher(fed, recorder.get(), dispatch_options);
  RunFeeder feeder(req, scenario, sim, *producer, dispatcher, recorder.get(), out_dir,
                   figures ? static_cast<std::size_t>(estimator_config.paper.tracker.max_track_frames) : 0, wall0);
  const RunRecord rec = feeder.run();
  const FrameProducerStats produced = producer->stats();
  producer.reset();  // the render thread ends here, with its renderer
  if (recorder) recorder->finish();
  if (rec.frames < 2) throw std::runtime_error("scenario produced fewer than 2 camera frames");
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  const OutageWindow outage = outageWindowOf(scenario);
  nlohmann::json m = runFigures(scenario, rec, outage, wall_s, producer_options, req.pipeline ? req.draw_threads : 0, produced);
  m["pipeline"]["shared_tracks"] = sharing.sharedGroups();  // each group tracked once
  if (cache) m["frame_cache"] = frameCacheReport(*cache);
  const std::vector<hil::EstimatorFeed> feeds = dispatcher.takeFeeds();
  std::vector<eval::Trajectory> trajectories;
  for (const auto& f : feeds) trajectories.push_back(eval::cameraTrajectory(f.odometry->name(), f.poses));
  const Scores scores = scoreEstimators(feeds, trajectories, rec, outage, m);
  if (!out_dir.empty())
    writeRunFolder({out_dir, scenario, estimator_config, figures}, rec, trajectories, scores, estuary, m);
  RunOutcome out;
  out.metrics = m;
  out.out_dir = out_dir;
  for (const auto& [name, pr] : scores.paper) out.paper_errors_m[name] = pr.error_m;
  return out;
}

}  // namespace tamar::tools
