#include "tamar/sim/versions.hpp"

#include <GeographicLib/Config.h>
#include <LinearMath/btScalar.h>

namespace tamar::sim {

std::string simLibraryVersions() {
  const int bullet = btGetVersion();
  return "Bullet " + std::to_string(bullet / 100) + "." + std::to_string(bullet % 100) +
         ", GeographicLib " GEOGRAPHICLIB_VERSION_STRING;
}

}  // namespace tamar::sim
