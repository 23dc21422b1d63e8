# tamar::config — the one strict YAML reader (config::Reader) and its unknown-key hint. Every
# options section is read through it: sim/ (scenarios), scenes/ (scene:) and tools/ (estimator:).
# Depends on yaml-cpp and Eigen only; the estimator never links it (YAML stays out of the method).
tamar_add_library(NAME config
  SOURCES
    src/reader.cpp
  PUBLIC_DEPS yaml-cpp Eigen3::Eigen
  PRIVATE_DEPS)
