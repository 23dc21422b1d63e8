# tamar::estimator — the VO method, message types, evaluation. Depends on Eigen and OpenCV only.
tamar_add_library(NAME estimator
  SOURCES
    src/messages.cpp
    src/camera_model.cpp
    src/version.cpp
    src/so3.cpp
    src/orientation_integrator.cpp
    src/translation_solver.cpp
    src/epipolar.cpp
    src/mlesac.cpp
    src/window_refiner.cpp
    src/feature_tracker.cpp
    src/water_mask.cpp
    src/gps_anchor.cpp
    src/point_map.cpp
    src/percentile.cpp
    src/front_end.cpp
    src/dead_reckoning.cpp
    src/visual_odometry.cpp
  PUBLIC_DEPS Eigen3::Eigen opencv_core opencv_imgproc opencv_video opencv_calib3d
  PRIVATE_DEPS)
target_compile_definitions(tamar_estimator PRIVATE TAMAR_VERSION="${PROJECT_VERSION}")
add_subdirectory(synthetic)
add_subdirectory(peers)
add_subdirectory(ours)
add_subdirectory(eval)
