// Live checks of the HIL bench's client libraries.
#pragma once
#include <string>

namespace tamar::hil {

struct LibraryCheck {
  bool available = false;
  std::string detail;  ///< version and what was found, or why not
};

/// Aravis (GenICam cameras): library version at run time. Does not scan networks for cameras.
LibraryCheck probeAravis();
/// libgps: API version, and whether a gpsd answers on host:port (loopback by default).
LibraryCheck probeGpsd(const std::string& host = "127.0.0.1", const std::string& port = "2947");

}  // namespace tamar::hil
