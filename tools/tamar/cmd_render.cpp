// `tamar render [SCENARIO] [--time T | --frame N] [--seed S] [--set key=value ...] --out DIR [--map]`
// Renders one camera frame of a scenario's estuary: image.png (through the scenario's camera
// sensor), labels.png (pixel classes), depth.tiff (32-bit float metres, +inf for sky), stats.json;
// with --map also the top-down map (map.png, map.json).
// The camera pose comes from the route's kinematics (no physics): the body at arc length
// speed * t along the route, heading along it, level, on the wave surface at that point; then
// the scenario's camera mounting T_body_cam.
#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <optional>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "scenario_setup.hpp"
#include "tamar/eval/io.hpp"
#include "tamar/scenes/estuary.hpp"
#include "tamar/scenes/renderer.hpp"
#include "tamar/scenes/scene_options.hpp"
#include "tamar/sim/scenario.hpp"
#include "tamar/sim/wave_field.hpp"

namespace tamar::tools {
namespace {

struct RenderRequest {
  std::string scenario = sim::kDefaultScenario;
  double time_s = std::numeric_limits<double>::quiet_NaN();
  std::int64_t frame = -1;
  std::string seed;  ///< checked text (seedFrom); empty: the scenario's seed
  std::string out_dir;
  bool map = false;
  std::string poses_file;  ///< a TUM camera trajectory (a run's truth.tum): the pose at the time from it
  std::vector<std::string> overrides;
};

/// The camera pose a frame is rendered at, its time and its motion over the exposure.
struct FramePose {
  double t_s = 0.0;
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();  ///< T_start_end over the exposure
};

/// --poses: the sample of a TUM camera trajectory nearest t_s (a run's truth.tum holds one a frame,
/// at the frame's mid-exposure time). Its exposure motion is taken from the sample before it, as
/// `tamar run`'s renderer takes it from the frame before (EstuaryRenderer::render(T, t)); the first
/// sample takes it from the one after.
FramePose poseFromFile(const std::string& file, double t_s, double exposure_s) {
  const eval::Trajectory traj = eval::readTum(file);
  if (traj.poses.size() < 2) throw std::invalid_argument("render: --poses " + file + " holds fewer than two poses");
  auto gapTo = [&](std::size_t i) { return std::abs(nsToSeconds(traj.poses[i].t_ns) - t_s); };
  std::size_t best = 0;
  for (std::size_t i = 1; i < traj.poses.size(); ++i)
    if (gapTo(i) < gapTo(best)) best = i;
  if (gapTo(best) > 0.05)
    throw std::invalid_argument("render: --poses " + file + " has no pose within 0.05 s of " + std::to_string(t_s) +
                                " s (nearest " + std::to_string(gapTo(best)) + " s away)");
  auto iso = [&](std::size_t i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = traj.poses[i].q_world_body.normalized().toRotationMatrix();
    T.translation() = traj.poses[i].p_body_in_world_m;
    return T;
  };
  const std::size_t a = best > 0 ? best - 1 : best, b = best > 0 ? best : best + 1;
  FramePose out;
  out.t_s = nsToSeconds(traj.poses[best].t_ns);
  out.T_world_cam = iso(best);
  out.motion = scenes::exposureMotion(iso(a), nsToSeconds(traj.poses[a].t_ns), iso(b), nsToSeconds(traj.poses[b].t_ns),
                                      exposure_s);
  return out;
}

double routeLength(const std::vector<Eigen::Vector2d>& route) {
  double L = 0.0;
  for (std::size_t i = 0; i + 1 < route.size(); ++i) L += (route[i + 1] - route[i]).norm();
  return L;
}

/// Issue 16's mirror check: per column, the waterline is the first water pixel of labels below
/// land or structures; the band of `band` rows above it, flipped, is paired with the band below.
/// Returns the Pearson correlation of the grey levels over all such pairs (NaN: no waterline).
double mirrorCorrelation(const cv::Mat& grey, const cv::Mat& labels, int band = 30) {
  double n = 0, sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  for (int u = 0; u < labels.cols; ++u) {
    int w = -1;
    for (int v = 1; v < labels.rows; ++v) {
      const int above = labels.at<std::uint8_t>(v - 1, u), here = labels.at<std::uint8_t>(v, u);
      if (here == scenes::kLabelWater && (above == scenes::kLabelLand || above == scenes::kLabelStructure)) {
        w = v;
        break;
      }
    }
    if (w < band || w + band > labels.rows) continue;
    for (int k = 0; k < band; ++k) {
      if (labels.at<std::uint8_t>(w + k, u) != scenes::kLabelWater) break;
      const double a = grey.at<std::uint8_t>(w - 1 - k, u), b = grey.at<std::uint8_t>(w + k, u);
      n += 1, sa += a, sb += b, saa += a * a, sbb += b * b, sab += a * b;
    }
  }
  if (n < 100) return std::numeric_limits<double>::quiet_NaN();
  const double cov = sab / n - sa / n * sb / n, va = saa / n - sa / n * sa / n, vb = sbb / n - sb / n * sb / n;
  return cov / std::sqrt(std::max(va * vb, 1e-12));
}

/// Standard deviation of the grey image minus its 5 x 5 box mean over the sky (labels 0, 4 px
/// away from anything else): the sensor's noise where the scene is smooth.
double skyHighPassStd(const cv::Mat& grey, const cv::Mat& labels) {
  cv::Mat sky = labels == scenes::kLabelSky, inner, g, mean, hp;
  cv::erode(sky, inner, cv::Mat(), cv::Point(-1, -1), 4);
  if (cv::countNonZero(inner) < 100) return std::numeric_limits<double>::quiet_NaN();
  grey.convertTo(g, CV_32F);
  cv::blur(g, mean, cv::Size(5, 5));
  hp = g - mean;
  cv::Scalar m, sd;
  cv::meanStdDev(hp, m, sd, inner);
  return sd[0];
}

/// Columns x rows of an 8 x 6 grid over the image that hold at least one corner.
std::pair<int, int> cornerSpread(const std::vector<cv::Point2f>& corners, cv::Size size) {
  bool col[8] = {}, row[6] = {};
  for (const auto& c : corners) {
    col[std::clamp(static_cast<int>(c.x * 8 / size.width), 0, 7)] = true;
    row[std::clamp(static_cast<int>(c.y * 6 / size.height), 0, 5)] = true;
  }
  return {static_cast<int>(std::count(col, col + 8, true)), static_cast<int>(std::count(row, row + 6, true))};
}

/// Body pose at time t along the route (kinematic): position at arc length speed * t, heading
/// along the segment, z on the wave surface.
Eigen::Isometry3d routePose(const std::vector<Eigen::Vector2d>& route, double speed_mps, double t_s,
                            const sim::WaveField& waves) {
  double s = std::max(0.0, speed_mps * t_s);
  for (std::size_t i = 0; i + 1 < route.size(); ++i) {
    const Eigen::Vector2d d = route[i + 1] - route[i];
    const double len = d.norm();
    if (s <= len || i + 2 == route.size()) {
      const double f = len > 0 ? std::min(s / len, 1.0) : 0.0;
      const Eigen::Vector2d p = route[i] + f * d;
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = Eigen::AngleAxisd(std::atan2(d.y(), d.x()), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      T.translation() = Eigen::Vector3d(p.x(), p.y(), waves.height(p.x(), p.y(), t_s));
      return T;
    }
    s -= len;
  }
  throw std::invalid_argument("render: the route has no segments");
}

void writeJson(const std::filesystem::path& p, const nlohmann::json& j) {
  std::ofstream f(p);
  if (!f) throw std::runtime_error("render: cannot write " + p.string());
  f << j.dump(2) << "\n";
  if (!f) throw std::runtime_error("render: write failed: " + p.string());
}

/// The time to render: --frame, else --time (0 by default); within the route.
double renderTime(const RenderRequest& req, const sim::Scenario& scenario) {
  double t_s = 0.0;
  if (req.frame >= 0) t_s = static_cast<double>(req.frame) / scenario.camera.timing.rate_hz;
  else if (std::isfinite(req.time_s)) t_s = req.time_s;
  if (!(t_s >= 0.0)) throw std::invalid_argument("render: --time must be >= 0");
  const double speed_mps = scenario.route.speed_kn * 1852.0 / 3600.0;
  const double t_end_s = routeLength(scenario.route.waypoints_enu_m) / speed_mps;
  if (t_s > t_end_s) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "render: --time %.3f s is past the end of the route (%.1f m at %.2f kn: %.3f s)", t_s,
                  routeLength(scenario.route.waypoints_enu_m), scenario.route.speed_kn, t_end_s);
    throw std::invalid_argument(buf);
  }
  return t_s;
}

/// stats.json of a rendered frame (without the renderer's and the pose's part); the finite depth
/// range in mn, mx (0 when there is none).
nlohmann::json frameStats(const sim::Scenario& scenario, double t_s, const scenes::RenderedFrame& f, double& mn,
                          double& mx) {
  const cv::Mat finite = f.depth_m < std::numeric_limits<float>::infinity();
  const int n_finite = cv::countNonZero(finite);
  if (n_finite > 0) cv::minMaxLoc(f.depth_m, &mn, &mx, nullptr, nullptr, finite);
  nlohmann::json stats;
  stats["scenario"] = scenario.name;
  stats["seed"] = scenario.seed;
  stats["time_s"] = t_s;
  stats["min_depth_m"] = n_finite > 0 ? nlohmann::json(mn) : nlohmann::json(nullptr);
  stats["max_depth_m"] = n_finite > 0 ? nlohmann::json(mx) : nlohmann::json(nullptr);
  stats["sky_fraction"] = 1.0 - static_cast<double>(n_finite) / f.depth_m.total();
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(f.grey, corners, 1000, 0.01, 8.0);
  stats["corners"] = corners.size();
  const auto [spread_cols, spread_rows] = cornerSpread(corners, f.grey.size());
  stats["corner_spread"] = {{"grid", "8x6"}, {"columns", spread_cols}, {"rows", spread_rows}};
  auto finiteOrNull = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  stats["mirror_correlation"] = finiteOrNull(mirrorCorrelation(f.grey, f.labels));
  stats["sky_highpass_std"] = finiteOrNull(skyHighPassStd(f.grey, f.labels));
  stats["labels_png"] = "0 sky, 1 water, 2 land and vegetation, 3 structures, 4 boats";
  stats["sensor"] = {{"enabled", scenario.camera.sensor.enabled}, {"gain", f.exposure.gain},
                     {"motion_blur_max_px", f.exposure.blur_max_px}};
  stats["corner_detector"] = {{"method", "cv::goodFeaturesToTrack"}, {"max_corners", 1000}, {"quality", 0.01},
                              {"min_distance_px", 8}};
  stats["render_ms"] = f.timing.total_ms;  // includes the first frame's shader compilation
  stats["timing_ms"] = {{"scene", f.timing.scene_ms}, {"water", f.timing.water_ms}, {"draw", f.timing.draw_ms},
                        {"readback", f.timing.readback_ms}, {"post", f.timing.post_ms},
                        {"reflection", f.timing.reflection_ms}, {"sensor", f.timing.sensor_ms}};
  stats["triangles_drawn"] = f.triangles_drawn;
  stats["depth_tiff"] = "z along the optical axis, metres, float32; +inf where only sky";
  return stats;
}

/// --map: the top-down map beside the frame.
void writeMap(const std::filesystem::path& dir, const scenes::Estuary& estuary) {
  const scenes::MapImage m = scenes::renderMap(estuary);
  if (!cv::imwrite((dir / "map.png").string(), m.bgr)) throw std::runtime_error("render: cannot write map.png");
  writeJson(dir / "map.json", {{"x_min_m", m.extent_m.min().x()}, {"x_max_m", m.extent_m.max().x()},
                               {"y_min_m", m.extent_m.min().y()}, {"y_max_m", m.extent_m.max().y()},
                               {"metres_per_px", m.metres_per_px}, {"width_px", m.bgr.cols},
                               {"height_px", m.bgr.rows}, {"frame", "world ENU; north up, east right"}});
}

int runRender(const RenderRequest& req) {
  if (req.out_dir.empty()) throw std::invalid_argument("render: --out DIR is required");
  const sim::Scenario scenario = loadScenarioFor(
      req.scenario, req.overrides, seedFrom(req.seed));
  const std::uint64_t seed = scenario.seed;
  const double t_s = renderTime(req, scenario);
  const double speed_mps = scenario.route.speed_kn * 1852.0 / 3600.0;

  const scenes::Estuary estuary = estuaryFor(scenario);
  const sim::WaveField waves(scenario.waves, seed);
  const PinholeRadtan& cam = scenario.camera.intrinsics;
  scenes::EstuaryRenderer renderer(estuary, cam, scenes::surfaceOf(waves));
  renderer.setSensor(scenario.camera.sensor, scenario.camera.exposure_s, seed);
  auto poseAt = [&](double t) {
    return routePose(scenario.route.waypoints_enu_m, speed_mps, t, waves) * scenario.camera.T_body_cam();
  };
  FramePose pose;
  if (!req.poses_file.empty()) {
    // The run's own pose (physics and waves), not the route's kinematics: the frame the run saw.
    pose = poseFromFile(req.poses_file, t_s, scenario.camera.exposure_s);
  } else {
    pose.t_s = t_s;
    pose.T_world_cam = poseAt(t_s);
    // The kinematic motion over the exposure (the pose 10 ms later, scaled to exposure_s).
    pose.motion = scenes::exposureMotion(pose.T_world_cam, t_s, poseAt(t_s + 0.01), t_s + 0.01, scenario.camera.exposure_s);
  }
  const Eigen::Isometry3d& T_world_cam = pose.T_world_cam;
  const scenes::RenderedFrame f = renderer.render(T_world_cam, pose.t_s, pose.motion);

  const std::filesystem::path dir(req.out_dir);
  std::filesystem::create_directories(dir);
  if (!cv::imwrite((dir / "image.png").string(), f.bgr)) throw std::runtime_error("render: cannot write image.png");
  if (!cv::imwrite((dir / "depth.tiff").string(), f.depth_m)) throw std::runtime_error("render: cannot write depth.tiff");
  if (!cv::imwrite((dir / "labels.png").string(), f.labels)) throw std::runtime_error("render: cannot write labels.png");
  double mn = 0, mx = 0;
  nlohmann::json stats = frameStats(scenario, pose.t_s, f, mn, mx);
  stats["pose_source"] = req.poses_file.empty() ? std::string("route kinematics (no physics)") : req.poses_file;
  stats["triangles_scene"] = renderer.sceneTriangles();
  const Eigen::Quaterniond q(T_world_cam.linear());
  stats["T_world_cam"] = {{"p_m", {T_world_cam.translation().x(), T_world_cam.translation().y(), T_world_cam.translation().z()}},
                          {"q_xyzw", {q.x(), q.y(), q.z(), q.w()}}};
  writeJson(dir / "stats.json", stats);
  if (req.map) writeMap(dir, estuary);
  std::printf("rendered %s t=%.3f s seed %llu: %d corners, depth %.2f..%.1f m, %.1f ms -> %s\n", scenario.name.c_str(),
              t_s, static_cast<unsigned long long>(seed), stats["corners"].get<int>(), mn, mx, f.timing.total_ms,
              dir.string().c_str());
  return 0;
}

}  // namespace

Command renderCommand() {
  auto req = std::make_shared<RenderRequest>();
  Command c;
  c.add = [req](CLI::App& app) {
    auto* sub = app.add_subcommand("render", "Render one camera frame of a scenario (image, depth, stats)");
    sub->add_option("scenario", req->scenario, "Scenario file or built-in name")->capture_default_str();
    auto* t = sub->add_option("--time", req->time_s, "Time into the scenario (s)")->check(nonNegativeFinite());
    auto* n = sub->add_option("--frame", req->frame, "Camera frame number (time = N / camera rate)")
                  ->check(CLI::NonNegativeNumber);
    t->excludes(n);
    n->excludes(t);
    sub->add_option("--seed", req->seed, "Seed of the estuary and waves (default: the scenario's)")
        ->check(seedNumber());
    sub->add_option("--out", req->out_dir, "Output folder")->required()->check(nonEmpty());
    sub->add_flag("--map", req->map, "Also write the top-down map (map.png, map.json)");
    sub->add_option("--poses", req->poses_file,
                    "Camera poses (TUM, e.g. a run's truth.tum): render at the pose nearest the time, as the run saw it")
        ->check(CLI::ExistingFile);
    sub->add_option("--set", req->overrides, "Override a scenario key: dotted.key=value (repeatable)");
    return sub;
  };
  c.run = [req]() { return runRender(*req); };
  return c;
}

}  // namespace tamar::tools
