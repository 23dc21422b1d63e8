cmake_minimum_required(VERSION 3.25)
project(tamar VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "HIL simulator with synthetic estuary rendering and structure-less monocular VO")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(TAMAR_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TAMAR_BUILD_BENCHMARKS "Build the Google Benchmark targets" OFF)
option(TAMAR_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(TAMAR_EIGEN_NAN_INIT "Initialise Eigen matrices with NaN (debug aid)" OFF)
option(TAMAR_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

# Never -march=native or AVX: Debian's OpenGV is baseline x86-64 and mixed Eigen alignment crashes.
# ccache, when present, makes rebuilds and parallel work trees cheap (CCACHE_BASEDIR shares hits).
find_program(TAMAR_CCACHE ccache)
if(TAMAR_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${TAMAR_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${TAMAR_CCACHE})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(TamarHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video calib3d features2d)
find_package(PkgConfig REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

add_subdirectory(estimator)
add_subdirectory(config)
add_subdirectory(wire)
add_subdirectory(sim)
add_subdirectory(scenes)
add_subdirectory(hil)
add_subdirectory(tools)

if(TAMAR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(TAMAR_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()
