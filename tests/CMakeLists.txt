include(GoogleTest)

# Test support: data paths, and (added by the modules that need them) numeric Jacobians,
# seeded synthetic generators, fixtures.
add_library(tamar_test_support STATIC support/src/data.cpp support/src/process.cpp)
add_library(tamar::test_support ALIAS tamar_test_support)
target_include_directories(tamar_test_support PUBLIC support/include)
target_link_libraries(tamar_test_support PUBLIC GTest::gtest Eigen3::Eigen)
target_compile_definitions(tamar_test_support PRIVATE
  TAMAR_SOURCE_DIR="${CMAKE_SOURCE_DIR}" TAMAR_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
tamar_project_options(tamar_test_support)

add_subdirectory(architecture)
add_subdirectory(estimator)
add_subdirectory(config)
add_subdirectory(wire)
add_subdirectory(sim)
add_subdirectory(scenes)
add_subdirectory(hil)
add_subdirectory(tools)
add_subdirectory(peers)
add_subdirectory(ours)
add_subdirectory(eval)
