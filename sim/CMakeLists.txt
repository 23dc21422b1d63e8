# tamar::sim — clock, waves, boat (Bullet), sensors, geodesy, SiIMU02/NMEA codecs.
# Bullet in double precision (Debian's bullet-float64): positions hundreds of metres from the
# origin keep sub-micrometre resolution. Bullet headers stay private to sim/src.
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)

tamar_add_library(NAME sim
  SOURCES
    src/versions.cpp
    src/siimu02.cpp
    src/nmea.cpp
    src/geodesy.cpp
    src/wave_field.cpp
    src/clock.cpp
    src/world.cpp
    src/boat.cpp
    src/sensors.cpp
    src/scenario.cpp
    src/simulator.cpp
  PUBLIC_DEPS tamar::estimator yaml-cpp
  PRIVATE_DEPS PkgConfig::GEOGRAPHICLIB PkgConfig::BULLET64)
target_compile_definitions(tamar_sim PRIVATE TAMAR_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/scenes/scenarios")

if(TAMAR_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
