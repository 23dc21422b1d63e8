# Helpers shared by every folder. No global include directories or flags: everything is per target.

# Warnings as errors on our own targets only.
function(tamar_project_options target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror -Wno-deprecated-enum-enum-conversion)
  target_compile_features(${target} PUBLIC cxx_std_20)
  if(TAMAR_EIGEN_NAN_INIT)
    target_compile_definitions(${target} PUBLIC EIGEN_INITIALIZE_MATRICES_BY_NAN)
  endif()
  if(TAMAR_SANITIZE)
    target_compile_options(${target} PUBLIC -fsanitize=address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PUBLIC -fsanitize=address,undefined)
  endif()
endfunction()

# tamar_add_library(NAME <short> SOURCES ... PUBLIC_DEPS ... PRIVATE_DEPS ...)
# Creates tamar_<short> with alias tamar::<short>, public headers in include/.
function(tamar_add_library)
  cmake_parse_arguments(A "" "NAME" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(tamar_${A_NAME} STATIC ${A_SOURCES})
  add_library(tamar::${A_NAME} ALIAS tamar_${A_NAME})
  target_include_directories(tamar_${A_NAME} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(tamar_${A_NAME} PUBLIC ${A_PUBLIC_DEPS} PRIVATE ${A_PRIVATE_DEPS})
  tamar_project_options(tamar_${A_NAME})
endfunction()

# tamar_add_gtest(NAME <name> SOURCES ... LIBS ... LABELS unit|integration [TIMEOUT s] [ENVIRONMENT VAR=value ...]
#                 [RESOURCE_LOCK name])
# Every test executable links the test support library (data paths, numeric Jacobians).
function(tamar_add_gtest)
  cmake_parse_arguments(A "" "NAME;TIMEOUT;RESOURCE_LOCK" "SOURCES;LIBS;LABELS;ENVIRONMENT" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  tamar_use_offscreen_gl(${A_NAME})
  target_link_libraries(${A_NAME} PRIVATE ${A_LIBS} tamar::test_support GTest::gtest GTest::gtest_main)
  tamar_project_options(${A_NAME})
  if(NOT A_LABELS)
    set(A_LABELS unit)
  endif()
  # `tamar_unit_tests` builds only what `ctest -L unit` runs (the sanitize gate in .ci/run).
  if("unit" IN_LIST A_LABELS)
    if(NOT TARGET tamar_unit_tests)
      add_custom_target(tamar_unit_tests)
    endif()
    add_dependencies(tamar_unit_tests ${A_NAME})
  endif()
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  set(extra)
  if(A_RESOURCE_LOCK)  # tests of this executable never run at the same time as others holding it
    list(APPEND extra RESOURCE_LOCK ${A_RESOURCE_LOCK})
  endif()
  gtest_discover_tests(${A_NAME}
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    PROPERTIES LABELS "${A_LABELS}" TIMEOUT ${A_TIMEOUT} ${extra} ENVIRONMENT "${A_ENVIRONMENT}"
    DISCOVERY_TIMEOUT 60)
endfunction()

# tamar_add_benchmark(NAME <name> SOURCES ... LIBS ...)
function(tamar_add_benchmark)
  cmake_parse_arguments(A "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  tamar_use_offscreen_gl(${A_NAME})
  target_link_libraries(${A_NAME} PRIVATE ${A_LIBS} benchmark::benchmark)
  tamar_project_options(${A_NAME})
endfunction()

# Every executable that may render links the GL shim, then OSMesa, before anything else, with
# --no-as-needed so both stay first among DT_NEEDED (see scenes/gl_shim/gl_shim.cpp).
function(tamar_use_offscreen_gl target)
  target_link_options(${target} PRIVATE -Wl,--no-as-needed)
  target_link_libraries(${target} PRIVATE tamar_gl_shim ${OSMESA_LIBRARY})
endfunction()
