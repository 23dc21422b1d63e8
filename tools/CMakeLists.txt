# tools/ — the `tamar` command line, the only place that wires every library together.
# Everything but main.cpp is in the static library tamar_cli, so tests can link the commands.
find_package(MPI REQUIRED COMPONENTS CXX)

add_library(tamar_cli STATIC
  tamar/commands.cpp
  tamar/cmd_info.cpp
  tamar/cmd_eval.cpp
  tamar/montecarlo.cpp
  tamar/scenario_runner.cpp
  tamar/estimator_config.cpp
  tamar/estimator_registry.cpp
  tamar/cmd_run.cpp
  tamar/cmd_montecarlo.cpp
  tamar/report.cpp
  tamar/report_figures.cpp
  tamar/cmd_dump.cpp
  tamar/cmd_emit.cpp
  tamar/cmd_hil.cpp
  tamar/cmd_replay.cpp
  tamar/cmd_render.cpp
  tamar/scenario_setup.cpp
  tamar/frame_cache.cpp
  tamar/atomic_file.cpp
  tamar/study_checkpoints.cpp
  tamar/frame_pipeline.cpp)
target_include_directories(tamar_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tamar)
target_link_libraries(tamar_cli PUBLIC
  tamar::hil tamar::scenes tamar::sim tamar::wire tamar::config tamar::estimator tamar::eval tamar::peers tamar::ours
  CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json MPI::MPI_CXX)
target_compile_definitions(tamar_cli PRIVATE TAMAR_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
                                             TAMAR_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
tamar_project_options(tamar_cli)

add_executable(tamar tamar/main.cpp)
tamar_use_offscreen_gl(tamar)
target_link_libraries(tamar PRIVATE tamar_cli)
tamar_project_options(tamar)
