# libFuzzer targets of the wire codecs (preset `fuzz`, clang only; see cmake/TamarFuzz.cmake).
# Seed corpora: corpus/<name>/.
#   fuzz_wire_siimu02       SiIMU02 stream decoder (bytes)
#   fuzz_wire_nmea          NMEA parser and epoch assembler (bytes)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "TAMAR_BUILD_FUZZERS needs clang (libFuzzer); skipping wire fuzzers")
  return()
endif()
include(TamarFuzz)

foreach(name siimu02 nmea)
  tamar_add_fuzzer(fuzz_wire_${name} SOURCES fuzz_${name}.cpp ../src/siimu02.cpp ../src/nmea.cpp)
endforeach()
