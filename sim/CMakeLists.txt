# tamar::sim — clock, waves, boat (Bullet), sensors, geodesy, SiIMU02/NMEA codecs.
find_package(Bullet REQUIRED)
pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)

tamar_add_library(NAME sim
  SOURCES
    src/versions.cpp
  PUBLIC_DEPS tamar::estimator yaml-cpp
  PRIVATE_DEPS PkgConfig::GEOGRAPHICLIB ${BULLET_LIBRARIES})
target_include_directories(tamar_sim SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
