#include "scenario_setup.hpp"

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <variant>

#include "estimator_config.hpp"
#include "tamar/scenes/estuary.hpp"
#include "tamar/scenes/offscreen_context.hpp"
#include "tamar/scenes/renderer.hpp"
#include "tamar/scenes/scene_options.hpp"

#ifndef TAMAR_BUILD_TYPE
#define TAMAR_BUILD_TYPE "unknown"
#endif

namespace tamar::tools {

std::filesystem::path resolveScenario(const std::string& s) {
  if (s.find('/') != std::string::npos || s.ends_with(".yaml") || s.ends_with(".yml")) {
    if (!std::filesystem::exists(s)) throw std::runtime_error("scenario file not found: " + s);
    return s;
  }
  return sim::builtinScenarioPath(s);
}

sim::Scenario loadScenarioFor(const std::string& name_or_path, const std::vector<std::string>& overrides,
                              std::optional<std::uint64_t> seed) {
  std::vector<std::string> all = overrides;
  if (seed) all.push_back("seed=" + std::to_string(*seed));
  return sim::loadScenario(resolveScenario(name_or_path), all);
}

std::string canonicalYaml(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Scalar:
      return nlohmann::json(node.Scalar()).dump();
    case YAML::NodeType::Sequence: {
      std::string s = "[";
      for (std::size_t i = 0; i < node.size(); ++i) {
        if (i) s.push_back(',');
        s.append(canonicalYaml(node[i]));
      }
      s.push_back(']');
      return s;
    }
    case YAML::NodeType::Map: {
      std::vector<std::pair<std::string, std::string>> items;
      for (const auto& kv : node) items.emplace_back(canonicalYaml(kv.first), canonicalYaml(kv.second));
      std::sort(items.begin(), items.end());
      std::string s = "{";
      for (std::size_t i = 0; i < items.size(); ++i) {
        if (i) s.push_back(',');
        s.append(items[i].first);
        s.push_back(':');
        s.append(items[i].second);
      }
      s.push_back('}');
      return s;
    }
  }
  return "null";
}

FrameCacheKey frameCacheKeyFor(const std::string& name_or_path, const std::vector<std::string>& overrides,
                               std::optional<std::uint64_t> seed) {
  std::vector<std::string> all = overrides;
  if (seed) all.push_back("seed=" + std::to_string(*seed));
  YAML::Node doc = sim::loadScenarioDocument(resolveScenario(name_or_path), all);
  doc.remove("estimator");
  const sim::Scenario parsed = sim::parseScenario(doc, "frame cache key");
  std::string text = "tamar frame cache\n";
  text += "renderer_version: " + std::to_string(kFrameRendererVersion) + "\n";
  text += "vtk: " + scenes::vtkVersionString() + "\n";
  text += std::string("build: ") + TAMAR_BUILD_TYPE + ", " + __VERSION__ + "\n";
  text += "seed: " + std::to_string(parsed.seed) + "\n";
  text += "scenario: " + canonicalYaml(doc) + "\n";
  return FrameCacheKey::fromText(std::move(text));
}

hil::ImuNoiseModel imuNoiseOf(const sim::Scenario& scenario) {
  hil::ImuNoiseModel n;
  n.rate_hz = scenario.imu.timing.rate_hz;
  n.gyroscope_noise_density = scenario.imu.gyroscope_noise_density;
  n.gyroscope_random_walk = scenario.imu.gyroscope_random_walk;
  n.accelerometer_noise_density = scenario.imu.accelerometer_noise_density;
  n.accelerometer_random_walk = scenario.imu.accelerometer_random_walk;
  return n;
}

namespace {
ScenarioCalibration calibrationOf(const sim::Scenario& scenario, const sim::Simulator& sim) {
  ScenarioCalibration c;
  c.estimators = estimatorConfigFor(scenario, sim);
  c.origin = scenario.origin;
  c.camera = sim.intrinsics();
  c.camera_rate_hz = scenario.camera.timing.rate_hz;
  c.gps_latency_s = scenario.gps.latency_s;
  c.T_body_cam = sim.T_body_cam();
  c.T_body_imu = sim.T_body_imu();
  c.imu_noise = imuNoiseOf(scenario);
  return c;
}
}  // namespace

scenes::Estuary estuaryFor(const sim::Scenario& scenario) {
  const scenes::SceneOptions options = scenes::loadSceneOptions(scenario.scene, scenario.source);
  return scenes::EstuaryGenerator(options).generate(scenario.route.waypoints_enu_m, scenario.seed);
}

std::unique_ptr<scenes::EstuaryRenderer> cameraRendererFor(const sim::Scenario& scenario, const scenes::Estuary& estuary,
                                                           const sim::Simulator& sim, int draw_threads) {
  auto r = std::make_unique<scenes::EstuaryRenderer>(estuary, sim.intrinsics(), scenes::surfaceOf(sim.waves()),
                                                     draw_threads);
  r->setSensor(scenario.camera.sensor, scenario.camera.exposure_s, scenario.seed);
  return r;
}

CameraFrame renderCameraFrame(scenes::EstuaryRenderer& renderer, const sim::CameraEvent& event, double* render_ms,
                              cv::Mat* labels) {
  return cameraFrameOf(renderer.render(event.T_world_cam, nsToSeconds(event.t_ns)), event, render_ms, labels);
}

CameraFrame cameraFrameOf(const scenes::RenderedFrame& img, const sim::CameraEvent& event, double* render_ms,
                          cv::Mat* labels) {
  if (render_ms) *render_ms = img.timing.total_ms;
  if (labels) *labels = img.labels;
  CameraFrame f;
  f.t_ns = event.t_ns;
  f.frame_id = event.frame_id;
  f.exposure_s = event.exposure_s;
  f.image = img.grey.clone();
  return f;
}

ScenarioCalibration calibrationFor(const sim::Scenario& scenario) {
  sim::Simulator sim(scenario);
  return calibrationOf(scenario, sim);
}

SimulatedSensors simulateSensors(const sim::Scenario& scenario, bool render,
                                 const std::function<void(std::size_t, std::size_t)>& progress) {
  sim::Simulator sim(scenario);
  SimulatedSensors out;
  out.calibration = calibrationOf(scenario, sim);
  out.nmea = sim.nmeaOptions();
  out.duration_s = scenario.duration_s;
  std::unique_ptr<scenes::Estuary> estuary;
  std::unique_ptr<scenes::EstuaryRenderer> renderer;
  if (render) {
    estuary = std::make_unique<scenes::Estuary>(estuaryFor(scenario));
    renderer = cameraRendererFor(scenario, *estuary, sim);
  }
  const auto expected = static_cast<std::size_t>(std::ceil(scenario.duration_s * scenario.camera.timing.rate_hz));
  const auto t0 = std::chrono::steady_clock::now();
  while (auto ev = sim.next()) {
    if (auto* e = std::get_if<sim::ImuEvent>(&*ev)) {
      out.imu.push_back(*e);
    } else if (auto* g = std::get_if<sim::GpsEvent>(&*ev)) {
      out.gps.push_back(*g);
    } else if (auto* c = std::get_if<sim::CameraEvent>(&*ev)) {
      if (!render) continue;
      out.frames.push_back(renderCameraFrame(*renderer, *c));
      if (progress) progress(out.frames.size(), expected);
    }
  }
  out.render_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

RenderedRoute::RenderedRoute(const sim::Scenario& scenario)
    : sim_(scenario), estuary_(estuaryFor(scenario)), renderer_(cameraRendererFor(scenario, estuary_, sim_)) {}

RenderedRoute::~RenderedRoute() = default;

std::optional<hil::FrameRequest> RenderedRoute::nextEvent() {
  while (auto ev = sim_.next())
    if (auto* c = std::get_if<sim::CameraEvent>(&*ev)) {
      pending_ = *c;
      return hil::FrameRequest{c->t_ns, c->frame_id};
    }
  return std::nullopt;
}

CameraFrame RenderedRoute::frameFor(const hil::FrameRequest& request) {
  if (request.frame_id != pending_.frame_id || request.t_ns != pending_.t_ns)
    throw std::logic_error("RenderedRoute::frameFor: frame " + std::to_string(request.frame_id) +
                           " is not the last one requested (" + std::to_string(pending_.frame_id) + ")");
  return renderCameraFrame(*renderer_, pending_);
}

hil::PacedWriter::ChunkSource simImuChunks(const sim::Scenario& scenario) {
  auto sim = std::make_shared<sim::Simulator>(scenario);
  return [sim](hil::PacedChunk& out) {
    while (auto ev = sim->next()) {
      if (const auto* e = std::get_if<sim::ImuEvent>(&*ev)) {
        out = hil::siimu02TimedChunk(e->sample.t_ns, e->raw);
        return true;
      }
    }
    return false;
  };
}

hil::PacedWriter::ChunkSource simGpsChunks(const sim::Scenario& scenario, std::int64_t utc_ns_at_t0) {
  auto sim = std::make_shared<sim::Simulator>(scenario);
  wire::NmeaEncodeOptions nmea = sim->nmeaOptions();
  nmea.utc_ns_at_t0 = utc_ns_at_t0;
  nmea.validate();
  return [sim, nmea](hil::PacedChunk& out) {
    while (auto ev = sim->next()) {
      if (const auto* g = std::get_if<sim::GpsEvent>(&*ev)) {
        out = hil::nmeaTimedChunk(g->t_arrival_ns, g->measurement.fix, nmea);
        return true;
      }
    }
    return false;
  };
}

}  // namespace tamar::tools
