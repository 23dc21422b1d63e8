# tamar::eval — trajectory evaluation: the paper's spline/arc-length/affine metric (sec. IV-A,
# eq. 17-19), unaligned error against truth, ATE/RPE/drift, trajectory file readers and writers,
# and the plot helper. Depends on Eigen, GeographicLib and tamar::estimator only.
pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)

tamar_add_library(NAME eval
  SOURCES
    src/trajectory.cpp
    src/io.cpp
    src/association.cpp
    src/alignment.cpp
    src/catmull_rom.cpp
    src/statistics.cpp
    src/paper_metric.cpp
    src/metrics.cpp
    src/plots.cpp
  PUBLIC_DEPS tamar::estimator Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::GEOGRAPHICLIB)
# Where the plot scripts live in the source tree; $TAMAR_PLOTS_DIR overrides it at run time.
target_compile_definitions(tamar_eval PRIVATE TAMAR_PLOTS_DIR="${PROJECT_SOURCE_DIR}/tools/plots")
