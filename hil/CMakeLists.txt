# tamar::hil — sensor sources (simulated, recorded, real drivers), emitters, recording.
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
pkg_check_modules(LIBGPS REQUIRED IMPORTED_TARGET libgps)

tamar_add_library(NAME hil
  SOURCES
    src/capabilities.cpp
  PUBLIC_DEPS tamar::estimator tamar::sim tamar::scenes
  PRIVATE_DEPS PkgConfig::ARAVIS PkgConfig::LIBGPS)
