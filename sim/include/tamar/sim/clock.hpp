// The one simulation clock (int64 ns) and the schedules of sensor events on it.
#pragma once

#include <cstdint>
#include <random>
#include <string>

#include "tamar/estimator/messages.hpp"

namespace tamar::sim {

/// When a periodic sensor fires: nominal instants offset + k / rate, each moved by a Gaussian
/// jitter (clamped to +-3 sigma, and sigma < period / 10 so events stay ordered).
struct SensorTiming {
  double rate_hz = 1.0;
  double offset_s = 0.0;  ///< first nominal instant
  double jitter_s = 0.0;  ///< standard deviation of the timing jitter
  /// throws std::invalid_argument naming `prefix`.field
  void validate(const std::string& prefix) const;
};

/// Event instants of one sensor on the clock; deterministic for its seed.
class PeriodicSchedule {
 public:
  PeriodicSchedule(const SensorTiming& timing, std::uint64_t seed);
  TimeNs next() const { return next_ns_; }
  std::uint64_t index() const { return index_; }
  /// Moves to the following instant.
  void advance();
  TimeNs periodNs() const { return period_ns_; }

 private:
  TimeNs jittered(std::uint64_t k);
  SensorTiming timing_;
  TimeNs period_ns_;
  TimeNs offset_ns_;
  std::mt19937_64 rng_;
  std::uint64_t index_ = 0;
  TimeNs next_ns_ = 0;
};

/// Derives an independent stream seed for `stream` from a scenario seed (splitmix64 mixing), so
/// that each sensor's noise does not depend on which other sensors are enabled.
std::uint64_t streamSeed(std::uint64_t seed, std::uint64_t stream);

}  // namespace tamar::sim
