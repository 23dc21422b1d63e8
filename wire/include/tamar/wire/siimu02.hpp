// The Goodrich / Silicon Sensing SiIMU02 serial message: encoder, byte-stream decoder, and the
// map between its left-handed output axes and the right-handed IMU body frame.
//
// Message model (../shared/notes/siimu02.md): 68 bytes = 34 big-endian 16-bit words.
//   0-1   header 0x55 0xAA                                     (confirmed: public recorder code)
//   2-3   message count, wraps at 65536                        (confirmed)
//   4-23  axis 1: rate deg/s, quadrature deg/s, resonator Hz, accel g, accel temperature degC,
//         each an IEEE-754 float, big-endian                   (confirmed: field order and units)
//   24-43 axis 2, 44-63 axis 3: the same five fields           (confirmed)
//   64-65 status / built-in-test word                          (bit meanings: from the DMU11 relative)
//   66-67 checksum: two's complement of the 16-bit sum of words 0-32, so all 34 words sum to 0
//         (ASSUMPTION from the DMU11 relative; the recorder never checked it)
// A healthy running unit is assumed to report status 0xC000 (periodic BIT reporting) — to be
// confirmed on a real unit.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tamar/estimator/messages.hpp"

namespace tamar::wire {

constexpr std::size_t kSiimu02MessageBytes = 68;
constexpr std::uint8_t kSiimu02Header0 = 0x55;
constexpr std::uint8_t kSiimu02Header1 = 0xAA;
constexpr std::uint16_t kSiimu02StatusHealthy = 0xC000;  ///< assumption, see above
constexpr double kStandardGravityMps2 = 9.80665;

/// One decoded message, in the unit's own (left-handed) axes 1, 2, 3 = array index 0, 1, 2.
struct Siimu02Message {
  std::uint16_t count = 0;
  std::array<float, 3> rate_dps{};        ///< angular rate (deg/s)
  std::array<float, 3> quadrature_dps{};  ///< gyro quadrature (deg/s)
  std::array<float, 3> resonator_hz{};    ///< ring resonator frequency (Hz)
  std::array<float, 3> accel_g{};         ///< specific force (g = 9.80665 m/s^2)
  std::array<float, 3> temperature_c{};   ///< accelerometer temperature (degC)
  std::uint16_t status = kSiimu02StatusHealthy;

  bool operator==(const Siimu02Message&) const = default;
};

/// The 68 bytes of one message, checksum included.
std::array<std::uint8_t, kSiimu02MessageBytes> encodeSiimu02(const Siimu02Message& msg);

/// The checksum word of bytes [0, 66): two's complement of the 16-bit sum of words 0-32.
std::uint16_t siimu02Checksum(const std::uint8_t* bytes66);

/// Decodes exactly one 68-byte message; nullopt (and `why`) when the header or checksum is wrong,
/// or when a float field is not finite (NaN or inf: a checksum does not make a value sane).
std::optional<Siimu02Message> decodeSiimu02(const std::uint8_t* bytes68, std::string* why = nullptr);

/// Finds messages in a byte stream: searches the header byte by byte, verifies the checksum,
/// checks the count continuity, resynchronises after garbage, and counts what it dropped.
/// Reads may be split anywhere (one byte at a time works).
class Siimu02Decoder {
 public:
  struct Stats {
    std::uint64_t good = 0;              ///< messages with a valid checksum
    std::uint64_t bad_checksum = 0;      ///< candidates at a 0x55AA header whose checksum failed
    std::uint64_t garbage_bytes = 0;     ///< bytes discarded that were not part of a good message
    std::uint64_t count_gaps = 0;        ///< times the count did not follow the previous one
    std::uint64_t missing_messages = 0;  ///< messages skipped over by those gaps (from the count)
    std::uint64_t non_finite = 0;        ///< checksum-valid messages rejected for a NaN/inf field
  };

  /// Appends every complete, valid message found in `data[0, n)` (with bytes kept from earlier
  /// pushes) to `out`, in stream order.
  void push(const std::uint8_t* data, std::size_t n, std::vector<Siimu02Message>& out);
  const Stats& stats() const { return stats_; }
  /// Bytes held waiting for the rest of a message.
  std::size_t pendingBytes() const { return buffer_.size(); }
  /// Unwrapped sequence number of the last good message (count plus 65536 per wrap).
  std::uint64_t lastSequence() const { return sequence_; }

 private:
  void advanceCount(std::uint16_t count);
  std::vector<std::uint8_t> buffer_;
  Stats stats_;
  bool have_count_ = false;
  std::uint16_t last_count_ = 0;
  std::uint64_t sequence_ = 0;
};

/// M = R_imu_siimu (docs/conventions.md): v_imu = M v_siimu, det M = -1. Assumed axis assignment:
/// axis 1 up, axis 2 forward, axis 3 starboard — to be checked on a real unit.
Eigen::Matrix3d siimu02AxisMap();

/// Converts units (deg/s -> rad/s, g -> m/s^2) and maps the triads through M into the right-handed
/// IMU body frame (frame kImuBody). `sequence` defaults to the message count.
ImuSample toImuSample(const Siimu02Message& msg, TimeNs t_ns);
ImuSample toImuSample(const Siimu02Message& msg, TimeNs t_ns, std::uint32_t sequence);

/// Housekeeping fields the IMU body sample does not carry.
struct Siimu02Housekeeping {
  std::array<float, 3> quadrature_dps{};
  std::array<float, 3> resonator_hz{};
  std::array<float, 3> temperature_c{25.0F, 25.0F, 25.0F};
  std::uint16_t status = kSiimu02StatusHealthy;
};

/// The inverse of toImuSample, for the emitter: a sample in kImuBody is mapped through M^T (= M^-1)
/// into the unit's axes; one already in kSiimu02 is only converted to deg/s and g.
Siimu02Message fromImuSample(const ImuSample& sample, std::uint16_t count,
                             const Siimu02Housekeeping& housekeeping = {});

}  // namespace tamar::wire
