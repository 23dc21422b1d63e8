#pragma once
#include <string>

namespace tamar::sim {
/// Versions of the libraries the simulation core links: Bullet, GeographicLib, yaml-cpp.
std::string simLibraryVersions();
}  // namespace tamar::sim
