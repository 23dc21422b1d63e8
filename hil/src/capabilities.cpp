#include "tamar/hil/capabilities.hpp"

#include <arv.h>
#include <gps.h>

#include <cerrno>
#include <cstring>

namespace tamar::hil {

LibraryCheck probeAravis() {
  LibraryCheck out;
  out.available = true;
  out.detail = "Aravis " + std::to_string(arv_get_major_version()) + "." +
               std::to_string(arv_get_minor_version()) + "." + std::to_string(arv_get_micro_version());
  return out;
}

LibraryCheck probeGpsd(const std::string& host, const std::string& port) {
  LibraryCheck out;
  out.available = true;
  out.detail = "libgps API " + std::to_string(GPSD_API_MAJOR_VERSION) + "." +
               std::to_string(GPSD_API_MINOR_VERSION);
  gps_data_t data{};
  errno = 0;
  if (gps_open(host.c_str(), port.c_str(), &data) == 0) {
    out.detail += "; gpsd answers at " + host + ":" + port;
    gps_close(&data);
  } else {
    out.detail += "; no gpsd at " + host + ":" + port + " (" + gps_errstr(errno) + ")";
  }
  return out;
}

}  // namespace tamar::hil
