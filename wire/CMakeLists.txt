# tamar::wire — what crosses the wire between the boat's sensors and the estimator: the SiIMU02
# and NMEA codecs (both ends: the simulator encodes, the bench's drivers decode) and geodesy
# (WGS84 <-> local ENU). Depends on the estimator's message types only; used by sim/ and hil/.
pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)

tamar_add_library(NAME wire
  SOURCES
    src/siimu02.cpp
    src/nmea.cpp
    src/geodesy.cpp
  PUBLIC_DEPS tamar::estimator
  PRIVATE_DEPS PkgConfig::GEOGRAPHICLIB)

if(TAMAR_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
