// Sensor sources: what the HIL bench reads the camera, the IMU and the GPS through. Each has
// three kinds of backend — simulated (in process), recorded log (replay), real driver — and they
// all deliver the estimator's own message types (tamar/estimator/messages.hpp), stamped on the one
// Tamar clock (host CLOCK_MONOTONIC on the bench, docs/conventions.md). Any mix is allowed.
//
// Every read has a bounded wait: a source that stops delivering returns kTimeout, never blocks
// forever; bad input is counted in SourceCounters (never silently lost).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "tamar/estimator/messages.hpp"

namespace tamar::hil {

enum class ReadStatus {
  kOk,       ///< `out` holds the next message
  kTimeout,  ///< nothing arrived within the timeout (the source may still deliver later)
  kEnd,      ///< the source is exhausted (end of a log) or closed
};
const char* toString(ReadStatus s);

/// What a source has seen so far. `delivered + corrupt + dropped` accounts for every message the
/// device sent, as far as its counters can tell.
struct SourceCounters {
  std::uint64_t delivered = 0;      ///< messages handed out by next()
  std::uint64_t corrupt = 0;        ///< messages rejected (bad checksum, bad fields, bad status)
  std::uint64_t dropped = 0;        ///< messages known missing (sequence/frame-id gaps)
  std::uint64_t garbage_bytes = 0;  ///< bytes discarded while resynchronising (byte streams only)
  std::uint64_t timeouts = 0;       ///< next() calls that timed out
  std::string detail;               ///< source-specific summary (status words, gpsd state...)
};

/// Host CLOCK_MONOTONIC in nanoseconds: the Tamar clock on the bench.
TimeNs monotonicNowNs();
/// Host CLOCK_REALTIME in nanoseconds (UTC since 1970), for mapping wall-clock stamps.
TimeNs realtimeNowNs();

class ImuSource {
 public:
  virtual ~ImuSource() = default;
  /// Human-readable description ("serial:/dev/ttyUSB0 (SiIMU02, 460800 8N2)").
  virtual std::string describe() const = 0;
  /// Waits at most `timeout_ms` for the next sample (in the `imu` body frame, after M).
  virtual ReadStatus next(ImuSample& out, int timeout_ms) = 0;
  virtual SourceCounters counters() const = 0;
};

class GpsSource {
 public:
  virtual ~GpsSource() = default;
  virtual std::string describe() const = 0;
  /// Waits at most `timeout_ms` for the next fix.
  virtual ReadStatus next(GpsFix& out, int timeout_ms) = 0;
  virtual SourceCounters counters() const = 0;
};

class CameraSource {
 public:
  virtual ~CameraSource() = default;
  virtual std::string describe() const = 0;
  /// Waits at most `timeout_ms` for the next frame.
  virtual ReadStatus next(CameraFrame& out, int timeout_ms) = 0;
  virtual SourceCounters counters() const = 0;
};

}  // namespace tamar::hil
