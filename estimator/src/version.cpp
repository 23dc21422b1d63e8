#include "tamar/estimator/version.hpp"

#include <Eigen/Core>
#include <opencv2/core/version.hpp>

#ifndef TAMAR_VERSION
#error "TAMAR_VERSION must be defined by the build"
#endif

namespace tamar {

std::string version() { return TAMAR_VERSION; }

std::string estimatorLibraryVersions() {
  return "Eigen " + std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
         std::to_string(EIGEN_MINOR_VERSION) + ", OpenCV " CV_VERSION;
}

}  // namespace tamar
