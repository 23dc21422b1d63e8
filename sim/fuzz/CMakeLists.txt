# libFuzzer targets (preset `fuzz`, clang only). They compile the sources they exercise directly
# so that nothing else in the tree needs to build with clang. Seed corpora: corpus/<name>/.
#   fuzz_sim_siimu02        SiIMU02 stream decoder (bytes)
#   fuzz_sim_nmea           NMEA parser and epoch assembler (bytes)
#   fuzz_sim_scenario       scenario loader (structure-aware: YAML from the loader's own keys)
#   fuzz_eval_trajectory_io TUM, KITTI and EuRoC readers (structure-aware: rows of hostile numbers)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "TAMAR_BUILD_FUZZERS needs clang (libFuzzer); skipping sim fuzzers")
  return()
endif()

pkg_check_modules(FUZZ_GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)
pkg_check_modules(FUZZ_BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
set(tamar_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -Wall -Wextra -Werror
                     -Wno-deprecated-enum-enum-conversion -Wno-deprecated-anon-enum-enum-conversion)

function(tamar_add_fuzzer name)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ../include ${CMAKE_SOURCE_DIR}/estimator/include
                                             ${CMAKE_SOURCE_DIR}/estimator/eval/include)
  target_include_directories(${name} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(${name} PRIVATE Eigen3::Eigen ${A_LIBS})
  target_compile_options(${name} PRIVATE ${tamar_fuzz_flags})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

foreach(name siimu02 nmea)
  tamar_add_fuzzer(fuzz_sim_${name} SOURCES fuzz_${name}.cpp ../src/siimu02.cpp ../src/nmea.cpp)
endforeach()

tamar_add_fuzzer(fuzz_sim_scenario
  SOURCES fuzz_scenario.cpp ../src/scenario.cpp ../src/world.cpp ../src/boat.cpp ../src/sensors.cpp ../src/clock.cpp ../src/geodesy.cpp
          ../src/wave_field.cpp ../src/siimu02.cpp ../src/nmea.cpp ${CMAKE_SOURCE_DIR}/estimator/src/camera_model.cpp
  LIBS yaml-cpp PkgConfig::FUZZ_GEOGRAPHICLIB PkgConfig::FUZZ_BULLET64)
target_compile_definitions(fuzz_sim_scenario PRIVATE TAMAR_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/scenes/scenarios")

tamar_add_fuzzer(fuzz_eval_trajectory_io
  SOURCES fuzz_trajectory_io.cpp ${CMAKE_SOURCE_DIR}/estimator/eval/src/io.cpp
          ${CMAKE_SOURCE_DIR}/estimator/eval/src/trajectory.cpp ${CMAKE_SOURCE_DIR}/estimator/src/messages.cpp
  LIBS PkgConfig::FUZZ_GEOGRAPHICLIB opencv_core)
