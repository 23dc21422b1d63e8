# tamar::estimator — the VO method, message types, evaluation. Depends on Eigen and OpenCV only.
tamar_add_library(NAME estimator
  SOURCES
    src/messages.cpp
    src/camera_model.cpp
    src/version.cpp
  PUBLIC_DEPS Eigen3::Eigen opencv_core opencv_imgproc opencv_video opencv_calib3d
  PRIVATE_DEPS)
target_compile_definitions(tamar_estimator PRIVATE TAMAR_VERSION="${PROJECT_VERSION}")
add_subdirectory(peers)
