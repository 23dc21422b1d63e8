tamar_add_gtest(NAME test_tools_cli SOURCES test_cli.cpp LIBS nlohmann_json::nlohmann_json LABELS integration)
add_dependencies(test_tools_cli tamar)
tamar_add_gtest(NAME test_tools_montecarlo SOURCES test_montecarlo.cpp LIBS tamar_cli)
tamar_add_gtest(NAME test_tools_mpi SOURCES test_mpi_world.cpp LIBS tamar_cli
  ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
tamar_add_gtest(NAME test_tools_run SOURCES test_run.cpp LIBS nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 600)
add_dependencies(test_tools_run tamar)
tamar_add_gtest(NAME test_tools_montecarlo_mpi SOURCES test_montecarlo_mpi.cpp LIBS nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 900 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
add_dependencies(test_tools_montecarlo_mpi tamar)
tamar_add_gtest(NAME test_tools_estimator_config SOURCES test_estimator_config.cpp test_config_lines.cpp LIBS tamar_cli)
tamar_add_gtest(NAME test_tools_report_dataset SOURCES test_report_dataset.cpp LIBS nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 600)
add_dependencies(test_tools_report_dataset tamar)
# The hostile-input corpus (tests/hostile/) through the `tamar` command line.
tamar_add_gtest(NAME test_tools_hostile SOURCES test_hostile.cpp LIBS nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 300)
add_dependencies(test_tools_hostile tamar)
tamar_add_gtest(NAME test_tools_frame_cache SOURCES test_frame_cache.cpp LIBS tamar_cli)
# Issue 18: no function in the libraries and tools over 100 lines (tools/long-functions counts
# from the signature to the closing brace); the script itself is checked on a fixture.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME LongFunctions.NoneOver100LinesInTheLibrariesAndTools
           COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/tools/long-functions --max 100 --fail-over 100
                   --allow ${CMAKE_CURRENT_SOURCE_DIR}/long_functions_allowed.txt estimator sim scenes hil tools wire config
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  add_test(NAME LongFunctions.ScriptFindsTheLongOnes
           COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/tools/long-functions --max 5 --fail-over 5
                   ${CMAKE_CURRENT_SOURCE_DIR}/long_function_fixture.cpp)
  set_tests_properties(LongFunctions.ScriptFindsTheLongOnes PROPERTIES
                       PASS_REGULAR_EXPRESSION
                       "longFree  \\(over 5\\)\n[^\n]*longInline  \\(over 5\\)\n[^\n]*Holder  \\(over 5\\)"
                       FAIL_REGULAR_EXPRESSION "shortFree")
  set_tests_properties(LongFunctions.NoneOver100LinesInTheLibrariesAndTools LongFunctions.ScriptFindsTheLongOnes
                       PROPERTIES LABELS unit)
endif()
# tamar beats dead reckoning in a short rendered outage (issue 14): about 80 s on 2 idle cores.
tamar_add_gtest(NAME test_tools_tamar_outage SOURCES test_tamar_outage.cpp LIBS nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 900)
add_dependencies(test_tools_tamar_outage tamar)
