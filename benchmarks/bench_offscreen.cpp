// Cost of making an OSMesa context and rendering a trivial VTK scene into it.
#include <benchmark/benchmark.h>

#include "tamar/scenes/offscreen_context.hpp"

static void BM_ProbeOffscreenRendering(benchmark::State& state) {
  for (auto _ : state) {
    auto c = tamar::scenes::probeOffscreenRendering();
    benchmark::DoNotOptimize(c.available);
    if (!c.available) state.SkipWithError(c.detail.c_str());
  }
}
BENCHMARK(BM_ProbeOffscreenRendering)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
