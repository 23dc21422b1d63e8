// The off-screen estuary renderer: VTK on an OSMesa context (no display, no GPU).
//
//   EstuaryRenderer::render(T_world_cam, t) -> {BGR image, grey, metric depth}
//
// The image is what the camera model PinholeRadtan sees: rendered as an undistorted pinhole view
// on a slightly larger canvas, then warped with the model's own distortion, so that
// PinholeRadtan::project of a scene point lands on the pixel where it is drawn. Depth is metric
// depth along the optical axis (z in the `cam` frame), +infinity where there is only sky.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/scenes/camera_sensor.hpp"
#include "tamar/scenes/estuary.hpp"
#include "tamar/sim/wave_field.hpp"

namespace tamar::scenes {

/// The water surface the renderer draws: (x_m, y_m, t_s) -> surface sample (world ENU). The
/// renderer holds no wave model; an empty function means flat, still water.
using SurfaceSampler = std::function<sim::WaveSample(double x_m, double y_m, double t_s)>;

/// The one wave field as the renderer's surface (the boat floats on the same function).
inline SurfaceSampler surfaceOf(const sim::WaveField& waves) {
  return [&waves](double x, double y, double t) { return waves.sample(x, y, t); };
}

/// Pixel classes of RenderedFrame::labels (labels.png): ground truth for water/sky segmentation.
constexpr int kLabelSky = 0, kLabelWater = 1, kLabelLand = 2, kLabelStructure = 3, kLabelBoat = 4;

/// Where the time of one frame went (milliseconds).
struct RenderTiming {
  double scene_ms = 0.0;     ///< LOD, culling, camera
  double water_ms = 0.0;     ///< sampling the wave field, shading the water mesh
  double reflection_ms = 0.0;  ///< the mirror pass (drawing at reflection_scale, read back, upload)
  double draw_ms = 0.0;      ///< VTK/OpenGL (llvmpipe) drawing, until finished
  double readback_ms = 0.0;  ///< colour and depth buffers read back
  double post_ms = 0.0;      ///< distortion warp, depth linearisation, labels, grey
  double sensor_ms = 0.0;    ///< the camera sensor (blur, noise, gain), when one is set
  double total_ms = 0.0;
};

struct RenderedFrame {
  cv::Mat bgr;      ///< CV_8UC3, camera width x height
  cv::Mat grey;     ///< CV_8UC1
  cv::Mat depth_m;  ///< CV_32F, z along the optical axis (m); +inf where nothing but sky
  cv::Mat labels;   ///< CV_8U, kLabelSky .. kLabelBoat per pixel (nearest, like depth)
  std::size_t triangles_drawn = 0;  ///< after level of detail and frustum culling
  RenderTiming timing;      ///< wall clock per stage
  RenderTiming cpu;         ///< CPU time of the whole process per stage (every thread: llvmpipe's, OpenCV's)
  ExposureReport exposure;  ///< what the sensor did (gain 1, no blur when there is no sensor)
};

class EstuaryRenderer {
 public:
  /// Builds the VTK scene (textures, actors) once. `estuary` must outlive the renderer only for
  /// the duration of this call (it is copied into GPU buffers). Throws std::runtime_error when no
  /// off-screen context can be made, std::invalid_argument for an invalid camera.
  ///
  /// `draw_threads` 0: render() and submit() draw in the calling thread, into the one scene
  /// built here. `draw_threads` N >= 1: N threads each build a copy of the scene (N x the
  /// memory) and draw the submitted frames in parallel (frame n on whichever is free: drawing
  /// carries nothing from one frame to the next), while one more thread finishes them in order;
  /// the frames are bit-identical to those of draw_threads 0. No GL is then used in the caller's
  /// thread. `surface` must then be safe to call from several threads at once (WaveField is).
  EstuaryRenderer(const Estuary& estuary, const PinholeRadtan& camera, SurfaceSampler surface = {},
                  int draw_threads = 0);
  ~EstuaryRenderer();
  EstuaryRenderer(const EstuaryRenderer&) = delete;
  EstuaryRenderer& operator=(const EstuaryRenderer&) = delete;

  /// Renders the view of a camera at pose T_world_cam (cam = OpenCV optical frame) at time t_s.
  /// With a sensor set, the image is then exposed by it; the motion over the exposure is taken
  /// from the previous call's pose when that was at most 0.5 s earlier (frames in time order).
  RenderedFrame render(const Eigen::Isometry3d& T_world_cam, double t_s);
  /// As above with the camera's motion over the exposure given (T_start_end, exposureMotion).
  RenderedFrame render(const Eigen::Isometry3d& T_world_cam, double t_s, const Eigen::Isometry3d& T_start_end);

  /// Pipelined rendering: submit() draws the view now, in the calling thread (the one that owns
  /// the GL context), and leaves the rest of the frame (distortion warp, depth, labels, the
  /// sensor) to the renderer's worker thread, where it overlaps the drawing of the next frame.
  /// take() returns the frames in the order submitted, each bit-identical to what render()
  /// would have given for the same sequence of calls. At most draw_threads + 2 frames wait to be
  /// drawn or finished: one more submit() waits until one is done (taken frames do not count;
  /// frames done but not taken do not wait). render() throws std::logic_error while frames are
  /// in flight; take() throws it when none are, and rethrows what a worker threw (after which
  /// the renderer takes no more frames). A pose that is not finite throws at submit().
  void submit(const Eigen::Isometry3d& T_world_cam, double t_s);
  RenderedFrame take();
  /// Frames submitted and not yet taken.
  std::size_t inFlight() const;

  /// Puts the Flea3's sensor behind the lens (none by default: ideal images, as tests need).
  void setSensor(const sim::CameraSensorOptions& options, double exposure_s, std::uint64_t seed);

  const PinholeRadtan& camera() const { return camera_; }
  /// Size of the undistorted canvas actually drawn (larger than the image when distorted).
  cv::Size canvasSize() const;
  std::size_t sceneTriangles() const { return scene_triangles_; }

 private:
  struct Impl;
  struct Drawn;     // a frame drawn and read back, waiting for its warp and sensor
  struct Pipeline;  // the worker thread and its queues
  static Drawn draw(Impl& I, const Eigen::Isometry3d& T_world_cam, double t_s, bool own_buffers);
  RenderedFrame finish(Drawn& drawn);
  Eigen::Isometry3d motionTo(const Eigen::Isometry3d& T_world_cam, double t_s);
  void submitWithMotion(const Eigen::Isometry3d& T_world_cam, double t_s, const Eigen::Isometry3d& T_start_end);
  void startPipeline(const Estuary* estuary, SurfaceSampler surface, int draw_threads);
  void drawLoop(Pipeline& P, Impl& scene);
  void finishLoop(Pipeline& P);
  static void updateWater(Impl& I, const Eigen::Isometry3d& T_world_cam, double t_s);
  /// `grey`: also the grey image (not when the sensor makes its own from the exposed colours).
  void postProcess(const cv::Mat& rgba, const cv::Mat& zraw, RenderedFrame& out, bool grey = true) const;
  std::unique_ptr<Impl> impl_;  ///< the scene, draw_threads 0; else each draw thread owns one
  const Impl* base_ = nullptr;  ///< a scene to read the canvas and warp maps from (any thread)
  PinholeRadtan camera_;
  int draw_threads_ = 0;
  std::size_t scene_triangles_ = 0;
  std::unique_ptr<CameraSensor> sensor_;
  double exposure_s_ = 0.0;
  bool has_last_ = false;
  Eigen::Isometry3d last_T_world_cam_ = Eigen::Isometry3d::Identity();
  double last_t_s_ = 0.0;
  std::unique_ptr<Pipeline> pipeline_;  // declared last: its thread stops before the rest goes
};

/// A top-down orthographic map of the scene with the route drawn, for trajectory plots.
struct MapImage {
  cv::Mat bgr;               ///< north up, east right
  Eigen::AlignedBox2d extent_m;  ///< world ENU (x, y) covered: left edge x_min, top edge y_max
  double metres_per_px = 1.0;
};

/// Renders the map of `estuary` over its route's extent plus `margin_m`, `width_px` wide.
MapImage renderMap(const Estuary& estuary, int width_px = 1200, double margin_m = 150.0);

/// Shi-Tomasi corners as the estimator detects them (cv::goodFeaturesToTrack: max 1000 corners,
/// quality 0.01, min distance 8 px): the number found in a grey image.
int countCorners(const cv::Mat& grey);

}  // namespace tamar::scenes
