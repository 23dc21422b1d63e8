# libFuzzer targets (preset `fuzz`, clang only; see cmake/TamarFuzz.cmake). Seed corpora: corpus/<name>/.
#   fuzz_sim_scenario       scenario loader (structure-aware: YAML from the loader's own keys)
#   fuzz_eval_trajectory_io TUM, KITTI and EuRoC readers (structure-aware: rows of hostile numbers)
# The wire codecs' fuzzers (SiIMU02, NMEA) are in wire/fuzz.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "TAMAR_BUILD_FUZZERS needs clang (libFuzzer); skipping sim fuzzers")
  return()
endif()
include(TamarFuzz)

pkg_check_modules(FUZZ_GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)
pkg_check_modules(FUZZ_BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
set(wire_src ${CMAKE_SOURCE_DIR}/wire/src)
set(config_src ${CMAKE_SOURCE_DIR}/config/src)

tamar_add_fuzzer(fuzz_sim_scenario
  SOURCES fuzz_scenario.cpp ../src/scenario.cpp ../src/world.cpp ../src/boat.cpp ../src/sensors.cpp ../src/clock.cpp
          ../src/wave_field.cpp ${wire_src}/geodesy.cpp ${wire_src}/siimu02.cpp ${wire_src}/nmea.cpp
          ${config_src}/reader.cpp ${CMAKE_SOURCE_DIR}/estimator/src/camera_model.cpp
  LIBS yaml-cpp PkgConfig::FUZZ_GEOGRAPHICLIB PkgConfig::FUZZ_BULLET64)
target_compile_definitions(fuzz_sim_scenario PRIVATE TAMAR_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/scenes/scenarios")

tamar_add_fuzzer(fuzz_eval_trajectory_io
  SOURCES fuzz_trajectory_io.cpp ${CMAKE_SOURCE_DIR}/estimator/eval/src/io.cpp
          ${CMAKE_SOURCE_DIR}/estimator/eval/src/trajectory.cpp ${CMAKE_SOURCE_DIR}/estimator/src/messages.cpp
  LIBS PkgConfig::FUZZ_GEOGRAPHICLIB opencv_core)
