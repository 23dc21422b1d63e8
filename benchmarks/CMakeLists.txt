# Benchmarks: built by tools/test, run by hand or by tools/bench. Figures go in closing notes.
tamar_add_benchmark(NAME bench_offscreen SOURCES bench_offscreen.cpp LIBS tamar::scenes)
tamar_add_benchmark(NAME bench_render SOURCES bench_render.cpp LIBS tamar::scenes)
find_package(opengv REQUIRED)  # bench_estimator compares with OpenGV's known-rotation solvers
tamar_add_benchmark(NAME bench_estimator SOURCES bench_estimator.cpp LIBS tamar::estimator tamar::synthetic tamar::peers tamar::ours opengv)
