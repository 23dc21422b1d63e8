// The SiIMU02 serial driver: bytes from a port (or a recorded raw file) in, stamped IMU samples
// out. Framing, checksum and count checks are the wire codec (tamar/wire/siimu02.hpp: one
// codec for both ends of the wire); this file adds what only the bench needs: the host-clock fit,
// the status word, the counters, and the port itself.
//
// Confirmed vs assumed facts about the unit are listed in wire/include/tamar/wire/siimu02.hpp and
// docs/hil.md (the checksum rule and the meaning of the status bits are assumptions).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include "tamar/hil/recording.hpp"
#include "tamar/hil/serial_port.hpp"
#include "tamar/hil/sources.hpp"
#include "tamar/wire/siimu02.hpp"

namespace tamar::hil {

struct CountClockOptions {
  TimeNs period_ns = 4'000'000;  ///< nominal message period (SiIMU02: 250 Hz)
  /// How fast the fitted offset may rise (device clock slower than nominal), parts per million of
  /// elapsed time. A falling offset (device faster) is followed at once by the minimum.
  double max_drift_ppm = 200.0;
  void validate() const;  ///< throws std::invalid_argument naming the field
};

/// Time stamps from a message count and the host arrival time. Every arrival is late by a
/// transport latency >= 0, so the least (arrival - sequence * period) seen is the best estimate of
/// the offset between the two clocks (a running minimum; transport jitter never makes a stamp
/// later, only the one least-delayed message matters). The minimum may leak upward by
/// max_drift_ppm to follow a device clock slower than nominal.
class CountClock {
 public:
  explicit CountClock(const CountClockOptions& options = {});
  /// `sequence` is the unwrapped count; `arrival_ns` the host time its last byte was read.
  TimeNs stamp(std::uint64_t sequence, TimeNs arrival_ns);
  TimeNs offsetNs() const { return offset_ns_; }
  bool fitted() const { return have_; }

 private:
  CountClockOptions options_;
  bool have_ = false;
  TimeNs offset_ns_ = 0;
  std::uint64_t last_sequence_ = 0;
};

/// The status / built-in-test word (bits from the DMU11 relative — an assumption to confirm on
/// a real unit, as is whether a set check bit means pass or fail).
struct Siimu02Status {
  std::uint16_t raw = 0;
  bool gyro_check[3] = {false, false, false};   ///< bits 0-2
  bool accel_check[3] = {false, false, false};  ///< bits 3-5
  bool ram = false, eprom = false;              ///< bits 6, 7
  bool gyro_frequency = false, gyro_rate = false, gyro_quadrature = false, gyro_pickoff = false;  ///< bits 8-11
  bool accel = false, accel_temperature = false;  ///< bits 12, 13
  int bit_mode = 0;  ///< bits 14-15: 0 startup/commanded BIT reporting, 1 startup BIT, 2 commanded BIT, 3 periodic
  std::string toString() const;  ///< "0xC000 periodic-BIT-reporting, flags: none"
};
Siimu02Status decodeSiimu02Status(std::uint16_t word);

struct Siimu02ReaderOptions {
  CountClockOptions clock;
  /// When false (file replay without host times) samples are stamped sequence * period.
  bool fit_host_clock = true;
  void validate() const { clock.validate(); }
};

/// Bytes in (any split), stamped samples out in the `imu` body frame (after M). Counts every
/// good, corrupt, missing and non-healthy message.
class Siimu02StreamReader {
 public:
  explicit Siimu02StreamReader(const Siimu02ReaderOptions& options = {});
  /// Feeds bytes that arrived at host time `arrival_ns`; appends completed samples to `out` and,
  /// when given, the decoded raw messages to `raw`.
  void push(const std::uint8_t* data, std::size_t n, TimeNs arrival_ns, std::vector<ImuSample>& out,
            std::vector<wire::Siimu02Message>* raw = nullptr);
  const wire::Siimu02Decoder::Stats& decoderStats() const { return decoder_.stats(); }
  SourceCounters counters() const;
  std::uint64_t statusNotHealthy() const { return status_not_healthy_; }
  const CountClock& clock() const { return clock_; }

 private:
  Siimu02ReaderOptions options_;
  wire::Siimu02Decoder decoder_;
  CountClock clock_;
  std::vector<wire::Siimu02Message> scratch_;
  bool have_count_ = false;
  std::uint16_t last_count_ = 0;
  std::uint64_t sequence_ = 0;
  std::uint64_t delivered_ = 0;
  TimeNs last_t_ns_ = 0;
  std::uint64_t status_not_healthy_ = 0;
  std::uint64_t clamped_ = 0;  ///< stamps raised to last + 1 ns while the clock fit settled
  std::uint16_t last_status_ = wire::kSiimu02StatusHealthy;
};

/// Called with every chunk read from the wire and its host arrival time (for raw recording).
using RawTap = std::function<void(const std::uint8_t* data, std::size_t n, TimeNs arrival_ns)>;

/// `serial:/dev/ttyUSB0`: the real unit (or an emitter's pty).
class Siimu02SerialSource : public ImuSource {
 public:
  Siimu02SerialSource(const std::string& path, const SerialOptions& serial = {},
                      const Siimu02ReaderOptions& reader = {});
  std::string describe() const override;
  ReadStatus next(ImuSample& out, int timeout_ms) override;
  SourceCounters counters() const override;
  void setRawTap(RawTap tap) { tap_ = std::move(tap); }
  const Siimu02StreamReader& reader() const { return reader_; }

 private:
  SerialPort port_;
  SerialOptions serial_;
  Siimu02StreamReader reader_;
  std::deque<ImuSample> queue_;
  std::vector<ImuSample> scratch_;
  RawTap tap_;
  std::uint64_t timeouts_ = 0;
};

/// `file:PATH`: a recorded raw byte stream. When PATH.idx exists (written by the recorder: one
/// "arrival_ns offset length" line per chunk) the original arrival times are replayed; otherwise
/// samples are stamped from the count alone.
class Siimu02FileSource : public ImuSource {
 public:
  explicit Siimu02FileSource(const std::string& path, const Siimu02ReaderOptions& reader = {});
  std::string describe() const override;
  ReadStatus next(ImuSample& out, int timeout_ms) override;
  SourceCounters counters() const override { return reader_.counters(); }
  const Siimu02StreamReader& reader() const { return reader_; }

 private:
  std::string path_;
  std::vector<std::uint8_t> bytes_;
  std::vector<RawChunk> chunks_;
  std::size_t next_chunk_ = 0;
  Siimu02StreamReader reader_;
  std::deque<ImuSample> queue_;
  std::vector<ImuSample> scratch_;
};

}  // namespace tamar::hil
