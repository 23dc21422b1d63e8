# tamar::synthetic — seeded synthetic data for the estimator's tests and benchmarks (no renderer,
# no physics): extreme-depth correspondences, and textured planes warped by true poses with gyro.
tamar_add_library(NAME synthetic
  SOURCES
    src/correspondences.cpp
    src/plane_sequence.cpp
    src/bank_sequence.cpp
  PUBLIC_DEPS tamar::estimator opencv_core opencv_imgproc
  PRIVATE_DEPS)
