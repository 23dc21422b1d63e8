#pragma once
#include <string>

namespace tamar {
/// Tamar's version, "MAJOR.MINOR.PATCH".
std::string version();
/// Eigen and OpenCV versions the estimator was built against, e.g. "Eigen 3.4.0, OpenCV 4.6.0".
std::string estimatorLibraryVersions();
}  // namespace tamar
