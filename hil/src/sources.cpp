#include "tamar/hil/sources.hpp"

#include <ctime>

namespace tamar::hil {

const char* toString(ReadStatus s) {
  switch (s) {
    case ReadStatus::kOk: return "ok";
    case ReadStatus::kTimeout: return "timeout";
    case ReadStatus::kEnd: return "end";
  }
  return "?";
}

namespace {
TimeNs clockNs(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}
}  // namespace

TimeNs monotonicNowNs() { return clockNs(CLOCK_MONOTONIC); }
TimeNs realtimeNowNs() { return clockNs(CLOCK_REALTIME); }

}  // namespace tamar::hil
