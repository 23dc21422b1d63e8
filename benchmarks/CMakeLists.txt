# Benchmarks: built by tools/test, run by hand or by tools/bench. Figures go in closing notes.
tamar_add_benchmark(NAME bench_offscreen SOURCES bench_offscreen.cpp LIBS tamar::scenes)
