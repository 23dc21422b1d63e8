# tamar::sim — clock, waves, boat (Bullet), sensors, scenarios. The wire codecs and geodesy are tamar::wire.
# Bullet in double precision (Debian's bullet-float64): positions hundreds of metres from the
# origin keep sub-micrometre resolution. Bullet headers stay private to sim/src.
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)

tamar_add_library(NAME sim
  SOURCES
    src/versions.cpp
    src/wave_field.cpp
    src/clock.cpp
    src/world.cpp
    src/boat.cpp
    src/sensors.cpp
    src/scenario.cpp
    src/simulator.cpp
  PUBLIC_DEPS tamar::estimator tamar::wire tamar::config yaml-cpp
  PRIVATE_DEPS PkgConfig::BULLET64)
target_compile_definitions(tamar_sim PRIVATE TAMAR_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/scenes/scenarios")

if(TAMAR_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
