// Rendering speed of the default estuary at 800x600 (flea3Default intrinsics and distortion),
// the camera sailing the default route looking to port at 6 kn (20 frames/s), with the realism
// of issue 16: reflections and the Flea3 sensor (noise, blur over the 5 ms exposure, gain).
// Prints frames/s, process CPU ms per frame (all threads: hardly load-dependent), the triangle
// count and the time split per stage as counters. Run: build/bin/bench_render
// Args: (waves on, depth mode 0 logarithmic (the default: per vertex on detail meshes) / 1 standard
// / 2 logarithmic per fragment everywhere, realism 0 off / 1 reflections + sensor, pipelined 0 / 1).
// TAMAR_BENCH_MIN_TIME_S (default 3) sets the time per configuration (longer runs for perf).
// Instructions independent of load: valgrind --tool=callgrind --instr-atstart=no
// build/bin/bench_render --benchmark_filter=BM_RenderDefaultEstuary/1/0/1 with TAMAR_BENCH_FRAMES=4
// counts only the timed frames (docs/rendering.md, "Level of detail, culling, speed").
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>  // under callgrind (--instr-atstart=no): count only the timed frames
#else
#define CALLGRIND_START_INSTRUMENTATION
#define CALLGRIND_STOP_INSTRUMENTATION
#endif

#include "tamar/scenes/estuary.hpp"
#include "tamar/scenes/offscreen_context.hpp"
#include "tamar/scenes/renderer.hpp"
#include "tamar/sim/scenario.hpp"

namespace {

using namespace tamar::scenes;

/// CPU time of the whole process (every thread, llvmpipe's rasterisers included), ms: a measure
/// of work that, unlike wall-clock frames/s, hardly depends on what else runs on the machine.
double processCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

Eigen::Isometry3d portCameraAt(const std::vector<Eigen::Vector2d>& route, double f) {
  const std::size_t i = std::min(route.size() - 2, static_cast<std::size_t>(f * (route.size() - 1)));
  const Eigen::Vector2d t = (route[i + 1] - route[i]).normalized();
  Eigen::Matrix3d R;
  R.col(2) = Eigen::Vector3d(-t.y(), t.x(), 0.0);
  R.col(0) = Eigen::Vector3d(t.x(), t.y(), 0.0);
  R.col(1) = R.col(2).cross(R.col(0));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  const double g = f * (route.size() - 1) - static_cast<double>(i);
  const Eigen::Vector2d p = (1 - g) * route[i] + g * route[i + 1];
  T.translation() = Eigen::Vector3d(p.x(), p.y(), 1.2);
  return T;
}

/// The surface `tamar run` draws on the default route: the default scenario's wave field
/// (halton_quay: JONSWAP, 48 components). Until 2026-12-25 the benchmark drew its own 64
/// sinusoids, three sin/cos pairs each: its water stage took 7.5 ms of CPU a frame, 4.0 with this.
const tamar::sim::WaveField& defaultWaves() {
  static const tamar::sim::WaveField waves(
      tamar::sim::loadScenario(tamar::sim::builtinScenarioPath("halton_quay")).waves, 1);
  return waves;
}

void BM_RenderDefaultEstuary(benchmark::State& state) {
  const auto route = defaultRoute();
  SceneOptions o;
  o.depth_mode = state.range(1) == 0 ? DepthMode::kLogarithmic
                 : state.range(1) == 1 ? DepthMode::kStandard
                                       : DepthMode::kLogarithmicFragment;
  const bool realism = state.range(2) != 0;
  o.reflections = realism;
  const Estuary e = EstuaryGenerator(o).generate(route, 1);
  // Pipelined: 0 serial render(); 1 submit/take, drawn in this thread; N >= 2: N - 1 draw threads.
  const int pipe = static_cast<int>(state.range(3));
  EstuaryRenderer r(e, tamar::flea3Default(), state.range(0) ? tamar::scenes::surfaceOf(defaultWaves()) : SurfaceSampler{},
                    pipe >= 2 ? pipe - 1 : 0);
  if (realism) r.setSensor(tamar::sim::CameraSensorOptions{}, 0.005, 1);
  const bool pipelined = state.range(3) != 0;
  r.render(portCameraAt(route, 0.5), 0.0);  // warm-up: shader compilation, texture upload
  RenderTiming sum, cpu;
  double tris = 0;
  int n = 0, submitted = 0;
  const double cpu0 = processCpuMs();
  const auto wall0 = std::chrono::steady_clock::now();
  CALLGRIND_START_INSTRUMENTATION;
  // 6 kn along the 800 m route at 20 frames/s: 0.154 m a frame (f steps of 0.154 / 800).
  auto poseOf = [&](int k) { return portCameraAt(route, 0.1 + 0.8 * (k % 400) / 400.0); };
  auto add = [&](const RenderedFrame& frame) {
    sum.scene_ms += frame.timing.scene_ms;
    sum.water_ms += frame.timing.water_ms;
    sum.draw_ms += frame.timing.draw_ms;
    sum.readback_ms += frame.timing.readback_ms;
    sum.post_ms += frame.timing.post_ms;
    sum.reflection_ms += frame.timing.reflection_ms;
    sum.sensor_ms += frame.timing.sensor_ms;
    sum.total_ms += frame.timing.total_ms;
    cpu.draw_ms += frame.cpu.draw_ms;
    cpu.reflection_ms += frame.cpu.reflection_ms;
    cpu.water_ms += frame.cpu.water_ms;
    cpu.post_ms += frame.cpu.post_ms;
    cpu.sensor_ms += frame.cpu.sensor_ms;
    cpu.readback_ms += frame.cpu.readback_ms;
    tris += static_cast<double>(frame.triangles_drawn);
    ++n;
  };
  for (auto _ : state) {
    if (!pipelined) {
      add(r.render(poseOf(submitted), 0.05 * submitted));
      ++submitted;
      continue;
    }
    // Pipelined (as tamar run renders): this frame is drawn while the last one is warped and
    // exposed in the renderer's worker thread.
    r.submit(poseOf(submitted), 0.05 * submitted);
    ++submitted;
    if (r.inFlight() > 1) add(r.take());
  }
  while (r.inFlight() > 0) add(r.take());
  CALLGRIND_STOP_INSTRUMENTATION;
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  state.counters["cpu_ms"] = (processCpuMs() - cpu0) / n;
  state.counters["fps"] = n / wall_s;  // frames out, first submitted to last taken
  state.counters["tris_drawn"] = tris / n;
  state.counters["tris_scene"] = static_cast<double>(r.sceneTriangles());
  state.counters["scene_ms"] = sum.scene_ms / n;
  state.counters["water_ms"] = sum.water_ms / n;
  state.counters["draw_ms"] = sum.draw_ms / n;
  state.counters["readback_ms"] = sum.readback_ms / n;
  state.counters["post_ms"] = sum.post_ms / n;
  state.counters["refl_ms"] = sum.reflection_ms / n;
  state.counters["sensor_ms"] = sum.sensor_ms / n;
  // The same split in process CPU time (all threads), the load-independent figure.
  state.counters["cpu_draw"] = cpu.draw_ms / n;
  state.counters["cpu_refl"] = cpu.reflection_ms / n;
  state.counters["cpu_water"] = cpu.water_ms / n;
  state.counters["cpu_post"] = cpu.post_ms / n;
  state.counters["cpu_sensor"] = cpu.sensor_ms / n;
  state.counters["cpu_readback"] = cpu.readback_ms / n;
  state.counters["canvas_px"] = r.canvasSize().area();
}
// Args: (waves on, depth mode: 0 logarithmic (the default split), 1 standard OpenGL depth,
// 2 logarithmic per fragment everywhere, realism).
// TAMAR_BENCH_FRAMES=N: exactly N timed frames (for callgrind) instead of TAMAR_BENCH_MIN_TIME_S.
benchmark::internal::Benchmark* renderArgs(benchmark::internal::Benchmark* b) {
  b->Args({0, 0, 0, 0})->Args({1, 0, 0, 0})->Args({1, 0, 1, 0})->Args({1, 0, 1, 1})->Args({1, 0, 1, 3})->Args({1, 1, 1, 0})->Args({1, 2, 1, 0})->Unit(benchmark::kMillisecond)->UseRealTime();
  if (const char* n = std::getenv("TAMAR_BENCH_FRAMES")) return b->Iterations(std::max(1, std::atoi(n)));
  return b->MinTime(std::getenv("TAMAR_BENCH_MIN_TIME_S") ? std::atof(std::getenv("TAMAR_BENCH_MIN_TIME_S")) : 3.0);
}
BENCHMARK(BM_RenderDefaultEstuary)->Apply([](benchmark::internal::Benchmark* b) { renderArgs(b); });

void BM_GenerateEstuary(benchmark::State& state) {
  const auto route = defaultRoute();
  for (auto _ : state) {
    const Estuary e = EstuaryGenerator(SceneOptions{}).generate(route, 1);
    benchmark::DoNotOptimize(e.meshes.size());
  }
}
BENCHMARK(BM_GenerateEstuary)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  // As `tamar` does (docs/rendering.md): llvmpipe's rasteriser threads, before any context.
  const std::string lp = tamar::scenes::configureRasteriserThreads();
  benchmark::AddCustomContext("LP_NUM_THREADS", lp);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
