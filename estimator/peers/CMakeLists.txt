# tamar::peers — the field's baselines we compare against: keyframe, map-based monocular VO with
# OpenCV (5-point, PnP) or OpenGV (2-point, known rotation), local bundle adjustment with Ceres.
# Separate from tamar::estimator, which depends on Eigen and OpenCV only.
find_package(opengv REQUIRED)
find_package(Ceres REQUIRED)
tamar_add_library(NAME peers
  SOURCES
    src/relative_motion.cpp
    src/map_geometry.cpp
    src/bundle_adjustment.cpp
    src/registration.cpp
    src/keyframe_vo.cpp
    src/frame_tracks.cpp
    src/anchored_output.cpp
    src/peer_odometry.cpp
  PUBLIC_DEPS tamar::estimator
  PRIVATE_DEPS opengv opencv_calib3d Ceres::ceres)
