#include "tamar/sim/clock.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tamar::sim {

void SensorTiming::validate(const std::string& prefix) const {
  if (!(rate_hz > 0.0 && rate_hz <= 10000.0))
    throw std::invalid_argument(prefix + ".rate_hz: must be in (0, 10000]");
  if (!(offset_s >= 0.0 && offset_s < 1000.0))
    throw std::invalid_argument(prefix + ".offset_s: must be in [0, 1000)");
  if (!(jitter_s >= 0.0 && jitter_s < 0.1 / rate_hz))
    throw std::invalid_argument(prefix + ".jitter_s: must be in [0, period / 10)");
}

std::uint64_t streamSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

PeriodicSchedule::PeriodicSchedule(const SensorTiming& timing, std::uint64_t seed)
    : timing_(timing),
      period_ns_(secondsToNs(1.0 / timing.rate_hz)),
      offset_ns_(secondsToNs(timing.offset_s)),
      rng_(seed) {
  timing_.validate("timing");
  next_ns_ = jittered(0);
}

TimeNs PeriodicSchedule::jittered(std::uint64_t k) {
  // Nominal instants from the exact rate (not an accumulated rounded period).
  const TimeNs nominal = offset_ns_ + static_cast<TimeNs>(std::llround(static_cast<double>(k) * 1e9 / timing_.rate_hz));
  if (timing_.jitter_s <= 0.0) return nominal;
  std::normal_distribution<double> n(0.0, 1.0);
  const double j = std::clamp(n(rng_), -3.0, 3.0) * timing_.jitter_s;
  return std::max<TimeNs>(0, nominal + secondsToNs(j));
}

void PeriodicSchedule::advance() {
  ++index_;
  next_ns_ = jittered(index_);
}

}  // namespace tamar::sim
