# libFuzzer targets for the byte-stream decoders (preset `fuzz`, clang only). They compile the
# codec sources directly so that nothing else in the tree needs to build with clang.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "TAMAR_BUILD_FUZZERS needs clang (libFuzzer); skipping sim fuzzers")
  return()
endif()

foreach(name siimu02 nmea)
  add_executable(fuzz_sim_${name} fuzz_${name}.cpp ../src/siimu02.cpp ../src/nmea.cpp)
  target_include_directories(fuzz_sim_${name} PRIVATE ../include ${CMAKE_SOURCE_DIR}/estimator/include)
  target_include_directories(fuzz_sim_${name} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(fuzz_sim_${name} PRIVATE Eigen3::Eigen)
  target_compile_options(fuzz_sim_${name} PRIVATE -fsanitize=fuzzer,address,undefined -g -Wall -Wextra -Werror
                                                  -Wno-deprecated-enum-enum-conversion -Wno-deprecated-anon-enum-enum-conversion)
  target_link_options(fuzz_sim_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
