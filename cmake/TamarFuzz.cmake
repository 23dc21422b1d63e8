# libFuzzer targets (preset `fuzz`, clang only). They compile the sources they exercise directly so
# that nothing else in the tree needs to build with clang. Used by wire/fuzz and sim/fuzz.
set(tamar_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -Wall -Wextra -Werror
                     -Wno-deprecated-enum-enum-conversion -Wno-deprecated-anon-enum-enum-conversion)

# tamar_add_fuzzer(<name> SOURCES ... LIBS ...): the public headers of estimator, eval, wire and sim.
function(tamar_add_fuzzer name)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/estimator/include
                                             ${CMAKE_SOURCE_DIR}/estimator/eval/include ${CMAKE_SOURCE_DIR}/wire/include
                                             ${CMAKE_SOURCE_DIR}/sim/include ${CMAKE_SOURCE_DIR}/config/include)
  target_include_directories(${name} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(${name} PRIVATE Eigen3::Eigen ${A_LIBS})
  target_compile_options(${name} PRIVATE ${tamar_fuzz_flags})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()
