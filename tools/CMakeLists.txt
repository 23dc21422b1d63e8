# tools/ — the `tamar` command line, the only place that wires every library together.
find_package(MPI REQUIRED COMPONENTS CXX)

add_executable(tamar
  tamar/main.cpp
  tamar/commands.cpp
  tamar/cmd_info.cpp)
tamar_use_offscreen_gl(tamar)
target_link_libraries(tamar PRIVATE
  tamar::hil tamar::scenes tamar::sim tamar::estimator
  CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json MPI::MPI_CXX)
target_compile_definitions(tamar PRIVATE TAMAR_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
tamar_project_options(tamar)
