// A scenario set up the way `tamar run` sets it up, for the commands that serve it in real time
// (`tamar emit all`, `tamar hil` with sim: sources and `--calib sim:`): the same loading (name or
// file, --set overrides, --seed), the same estimator options, and the simulator's sensor streams:
// all in advance with every frame rendered (`simulateSensors`, for `tamar hil`), or streamed as
// they are served (`RenderedRoute` for a render thread, `simImuChunks`, `simGpsChunks`: `emit all`).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "estimator_config.hpp"
#include "frame_cache.hpp"
#include "tamar/estimator/messages.hpp"
#include "tamar/estimator/visual_odometry.hpp"
#include "tamar/hil/emitters.hpp"
#include "tamar/hil/recording.hpp"
#include "tamar/hil/render_ahead.hpp"
#include "tamar/scenes/estuary.hpp"
#include "tamar/scenes/renderer.hpp"
#include "tamar/sim/scenario.hpp"
#include "tamar/sim/simulator.hpp"

namespace tamar::tools {

/// Resolves a built-in scenario name or a path (a path must exist).
std::filesystem::path resolveScenario(const std::string& name_or_path);

/// Loads a built-in name or a YAML file, applies `overrides` ("dotted.key=value") in order and
/// then the seed, exactly as `tamar run` does.
sim::Scenario loadScenarioFor(const std::string& name_or_path, const std::vector<std::string>& overrides,
                              std::optional<std::uint64_t> seed);

/// The frame cache key of a scenario loaded as loadScenarioFor does: the canonical text (map keys
/// sorted, scalars quoted) of its document with the overrides and seed applied and without its
/// `estimator:` section, the seed, kFrameRendererVersion, the VTK version and the build (type
/// and compiler: floating point may differ between builds).
FrameCacheKey frameCacheKeyFor(const std::string& name_or_path, const std::vector<std::string>& overrides,
                               std::optional<std::uint64_t> seed);

/// A YAML document as one line of canonical text: mappings sorted by key, scalars as JSON
/// strings, sequences in order; equal documents give equal text whatever their layout.
std::string canonicalYaml(const YAML::Node& node);

/// The scenario's seeded estuary: its `scene:` section over the route (errors name the file).
scenes::Estuary estuaryFor(const sim::Scenario& scenario);

/// Renders a camera event into the frame the estimators get (the image owns its pixels).
/// `render_ms`, when given, receives the renderer's own timing; `labels` the pixel classes.
CameraFrame renderCameraFrame(scenes::EstuaryRenderer& renderer, const sim::CameraEvent& event,
                              double* render_ms = nullptr, cv::Mat* labels = nullptr);
/// The same for a frame the renderer has already rendered (EstuaryRenderer::take()).
CameraFrame cameraFrameOf(const scenes::RenderedFrame& img, const sim::CameraEvent& event, double* render_ms = nullptr,
                          cv::Mat* labels = nullptr);

/// The renderer of a scenario's camera: its estuary, intrinsics, the wave surface, and the
/// Flea3 sensor of its `camera: sensor:` section (seeded by the scenario's seed). `draw_threads`
/// as EstuaryRenderer's (0: draws in the calling thread).
std::unique_ptr<scenes::EstuaryRenderer> cameraRendererFor(const sim::Scenario& scenario, const scenes::Estuary& estuary,
                                                           const sim::Simulator& sim, int draw_threads = 0);

/// What the live bench needs to estimate like `tamar run` does for this scenario.
struct ScenarioCalibration {
  EstimatorConfig estimators;      ///< every estimator's options as `tamar run` gives them (estimatorConfigFor)
  wire::GeodeticPoint origin;      ///< the world ENU origin
  PinholeRadtan camera;
  double camera_rate_hz = 0.0;
  double gps_latency_s = 0.0;      ///< the simulated receiver's epoch-to-output latency
  Eigen::Isometry3d T_body_cam = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_body_imu = Eigen::Isometry3d::Identity();
  hil::ImuNoiseModel imu_noise;    ///< the IMU model's rate and noise (EuRoC / Kalibr keys)
};
ScenarioCalibration calibrationFor(const sim::Scenario& scenario);

/// A dataset's calibration, from DIR/mav0/cam0/sensor.yaml (resolution, intrinsics,
/// distortion_coefficients, T_BS) and DIR/mav0/imu0/sensor.yaml (T_BS). Throws
/// std::invalid_argument naming the file and key when one is missing: no default is assumed.
struct DatasetCalibration {
  PinholeRadtan camera;
  Eigen::Isometry3d T_body_cam = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_body_imu = Eigen::Isometry3d::Identity();
};
DatasetCalibration readDatasetCalibration(const std::filesystem::path& dir);

/// Every estimator's options for a dataset: calibration from `calib_dir`, tuning from
/// `tuning_dir`/tamar/estimator.yaml (the documented defaults, said on stderr, when absent).
EstimatorConfig estimatorConfigForDataset(const std::filesystem::path& calib_dir, const std::filesystem::path& tuning_dir);

/// The scenario's IMU noise model as a dataset states it.
hil::ImuNoiseModel imuNoiseOf(const sim::Scenario& scenario);

/// The simulator's sensor output for a whole scenario, times in simulation ns (0 = start).
struct SimulatedSensors {
  ScenarioCalibration calibration;
  wire::NmeaEncodeOptions nmea;          ///< talker, geoid separation (UTC at 0 is the caller's)
  std::vector<sim::ImuEvent> imu;       ///< decoded sample + the unit's raw message
  std::vector<sim::GpsEvent> gps;       ///< fix at its epoch, arriving at t_arrival_ns
  std::vector<CameraFrame> frames;      ///< rendered grey frames (empty when not rendered)
  double duration_s = 0.0;
  double render_s = 0.0;                ///< wall time spent rendering
};

/// A scenario's frames in time order, rendered on the thread that calls it (the render thread of
/// hil::RenderAhead: construct it there too). Its own simulator gives the camera events; the
/// bench sees only their times (hil::FrameRequest), the pose stays here.
class RenderedRoute : public hil::FrameProducer {
 public:
  explicit RenderedRoute(const sim::Scenario& scenario);
  ~RenderedRoute() override;
  std::optional<hil::FrameRequest> nextEvent() override;
  CameraFrame frameFor(const hil::FrameRequest& request) override;

 private:
  sim::Simulator sim_;
  sim::CameraEvent pending_;  ///< the camera event of the last request
  scenes::Estuary estuary_;
  std::unique_ptr<scenes::EstuaryRenderer> renderer_;
};

/// The scenario's SiIMU02 messages as paced chunks (due at the sample time), generated as the
/// writer pulls them from a simulator of its own: memory does not grow with the route.
hil::PacedWriter::ChunkSource simImuChunks(const sim::Scenario& scenario);
/// Its GGA + RMC + VTG per fix, due at the fix's arrival, UTC = `utc_ns_at_t0` + t (streamed).
hil::PacedWriter::ChunkSource simGpsChunks(const sim::Scenario& scenario, std::int64_t utc_ns_at_t0);

/// Runs the simulator through the scenario; renders every frame when `render` (progress is
/// called after each, with frames done and total expected). Memory: 480 KB per 800x600 frame.
SimulatedSensors simulateSensors(const sim::Scenario& scenario, bool render,
                                 const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace tamar::tools
