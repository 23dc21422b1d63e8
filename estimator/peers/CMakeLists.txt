# tamar::peers — the field's baselines we compare against (OpenCV 5-point, OpenGV 2-point).
# Separate from tamar::estimator, which depends on Eigen and OpenCV only.
find_package(opengv REQUIRED)
tamar_add_library(NAME peers
  SOURCES
    src/relative_motion.cpp
    src/peer_odometry.cpp
  PUBLIC_DEPS tamar::estimator
  PRIVATE_DEPS opengv opencv_calib3d)
