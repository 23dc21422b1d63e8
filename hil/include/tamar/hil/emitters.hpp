// Emitters: simulated sensors served through the real interfaces in real time — SiIMU02 bytes on
// a pty or serial port paced at 250 Hz, NMEA on a pty that a private gpsd reads — plus the fault
// injection (garbage, split writes, bad checksums, drops) that proves the drivers' recovery.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "tamar/estimator/messages.hpp"
#include "tamar/wire/nmea.hpp"
#include "tamar/wire/siimu02.hpp"

namespace tamar::hil {

/// Bytes to write `due_ns` after the emitter's start.
struct PacedChunk {
  TimeNs due_ns = 0;
  std::vector<std::uint8_t> bytes;
};

/// Writes chunks to an fd at absolute deadlines (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME):
/// no drift accumulates, a late chunk is written at once and the next keeps its own deadline).
/// Runs on its own thread; stop() and the destructor end it within one chunk.
class PacedWriter {
 public:
  PacedWriter() = default;
  ~PacedWriter();
  PacedWriter(const PacedWriter&) = delete;
  PacedWriter& operator=(const PacedWriter&) = delete;

  /// The next chunk in due order (false: no more). Called on the writer's thread, right after the
  /// previous chunk was written, so a stream can be generated as it goes (bounded memory).
  using ChunkSource = std::function<bool(PacedChunk&)>;

  /// Starts writing `chunks` to `fd` (not owned; must stay open until join()). `start_ns` on
  /// CLOCK_MONOTONIC, or now when 0.
  void start(int fd, std::vector<PacedChunk> chunks, TimeNs start_ns = 0);
  /// The same, pulling each chunk from `next` (exceptions end the stream: error()).
  void start(int fd, ChunkSource next, TimeNs start_ns = 0);
  void join();
  void stop();
  bool finished() const { return finished_.load(); }
  std::uint64_t bytesWritten() const { return bytes_written_.load(); }
  std::uint64_t chunksLate() const { return late_.load(); }         ///< written after their deadline + 2 ms
  /// Not accepted within 1 s (no reader); after such a chunk the next ones are tried without
  /// waiting until one goes through, so a vanished reader costs no pacing.
  std::uint64_t bytesUnwritten() const { return unwritten_.load(); }
  std::uint64_t chunksUnwritten() const { return chunks_unwritten_.load(); }  ///< not (wholly) accepted
  std::uint64_t chunksWritten() const { return chunks_.load(); }              ///< chunks tried
  double maxLateMs() const { return max_late_ns_.load() * 1e-6; }             ///< worst write start after its deadline
  /// The chunk source threw: its message (after finished()); empty otherwise.
  std::string error() const;

 private:
  std::thread thread_;
  std::string error_;  ///< written by the thread before finished_
  std::atomic<std::uint64_t> chunks_{0}, chunks_unwritten_{0};
  std::atomic<std::int64_t> max_late_ns_{0};
  std::atomic<bool> stop_{false}, finished_{false};
  std::atomic<std::uint64_t> bytes_written_{0}, late_{0}, unwritten_{0};
};

/// Faults injected into a SiIMU02 stream (seeded: same seed, same faults).
struct Siimu02FaultOptions {
  double garbage_probability = 0.0;   ///< before a message, insert 1..max_garbage_bytes random bytes
  int max_garbage_bytes = 40;
  double corrupt_probability = 0.0;   ///< flip one payload bit (checksum then fails)
  double drop_probability = 0.0;      ///< leave the message out (its count is skipped)
  double split_probability = 0.0;     ///< split the message into two writes at a random byte
  std::uint64_t seed = 1;
  void validate() const;  ///< throws std::invalid_argument naming the field
};

/// What the emitter actually sent, for the test's bookkeeping.
struct Siimu02EmitLog {
  std::vector<wire::Siimu02Message> good;  ///< sent intact, in order
  std::uint64_t corrupted = 0;
  std::uint64_t dropped = 0;
  std::uint64_t garbage_bytes = 0;
};

/// Encodes `messages` (their counts as given) into chunks due every `period_ns`, with faults.
/// Garbage never contains 0x55, so it cannot fake a header.
std::vector<PacedChunk> siimu02Schedule(const std::vector<wire::Siimu02Message>& messages, TimeNs period_ns,
                                        const Siimu02FaultOptions& faults, Siimu02EmitLog* log = nullptr);

/// Samples (in the `imu` body frame, as the simulator produces them) to messages with counts
/// starting at `first_count` (wrapping at 65536).
std::vector<wire::Siimu02Message> siimu02Messages(const std::vector<ImuSample>& samples, std::uint16_t first_count);

/// NMEA for a list of fixes: GGA, RMC, VTG per fix, due at fix.t_ns - first fix's t_ns.
std::vector<PacedChunk> nmeaSchedule(const std::vector<GpsFix>& fixes, const wire::NmeaEncodeOptions& options = {});

/// A raw NMEA log (one sentence per line; '#' comment lines skipped), one line every `period_ns`.
std::vector<PacedChunk> nmeaLogSchedule(const std::string& path, TimeNs period_ns);

/// One SiIMU02 message due at `due_ns` (the chunk of siimu02TimedSchedule).
PacedChunk siimu02TimedChunk(TimeNs due_ns, const wire::Siimu02Message& message);

/// GGA + RMC + VTG of one fix due at `due_ns` (the chunk of nmeaTimedSchedule; options validated by the caller).
PacedChunk nmeaTimedChunk(TimeNs due_ns, const GpsFix& fix, const wire::NmeaEncodeOptions& options);

/// SiIMU02 messages (counts as given), each due at its own time (ns after the start).
std::vector<PacedChunk> siimu02TimedSchedule(const std::vector<std::pair<TimeNs, wire::Siimu02Message>>& messages);

/// GGA + RMC + VTG of each fix, due at its own time (its arrival, ns after the start). The fix's
/// t_ns is its epoch on the emitter's clock (0 = start); UTC = options.utc_ns_at_t0 + t_ns.
std::vector<PacedChunk> nmeaTimedSchedule(const std::vector<std::pair<TimeNs, GpsFix>>& fixes,
                                          const wire::NmeaEncodeOptions& options);

/// A common start for emitters that also send UTC: the CLOCK_MONOTONIC instant, at least
/// `delay_ns` from now, at which CLOCK_REALTIME reads a whole second (so NMEA's centisecond
/// times of epochs on whole seconds are exact). `utc_ns_at_start` gets that UTC.
TimeNs wholeSecondStart(TimeNs delay_ns, std::int64_t* utc_ns_at_start);

}  // namespace tamar::hil
