// NMEA 0183 for the GPS: encoders for GGA, RMC and VTG (what the simulated receiver sends), and a
// byte-stream parser that accepts any talker ($GP, $GN, $GL, ...) and rejects malformed sentences
// with a reason, counting them.
//
// Time: a GpsFix carries Tamar-clock nanoseconds; NMEA carries UTC. The encoder maps one onto the
// other with `utc_ns_at_t0` (UTC nanoseconds since the Unix epoch at Tamar time 0). The parser
// reports UTC nanoseconds since the Unix epoch (when RMC gives a date) and leaves the mapping onto
// the Tamar clock to the caller (hil/ fits it against the host clock).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <utility>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tamar/estimator/messages.hpp"

namespace tamar::wire {

constexpr double kMetresPerSecondPerKnot = 1852.0 / 3600.0;

/// 2012-06-15T10:00:00Z: the default UTC instant of Tamar time 0 in simulation.
constexpr std::int64_t kDefaultUtcNsAtT0 = 1339754400LL * 1'000'000'000LL;

struct NmeaEncodeOptions {
  std::string talker = "GP";                    ///< two upper-case letters
  std::int64_t utc_ns_at_t0 = kDefaultUtcNsAtT0;  ///< UTC (ns since 1970) at Tamar time 0
  double geoid_separation_m = 0.0;              ///< GGA: ellipsoid height - MSL height (m)
  void validate() const;                        ///< throws std::invalid_argument naming the field
};

/// XOR of the characters between '$' and '*' (exclusive).
std::uint8_t nmeaChecksum(std::string_view body);

/// Whole sentences "$..*HH\r\n". GGA reports quality 0 and empty position when !fix.fix_valid;
/// RMC reports status V (and keeps the last position fields empty) during dropouts; VTG mode N.
std::string encodeGga(const GpsFix& fix, const NmeaEncodeOptions& options = {});
std::string encodeRmc(const GpsFix& fix, const NmeaEncodeOptions& options = {});
std::string encodeVtg(const GpsFix& fix, const NmeaEncodeOptions& options = {});
std::string encodeGga(const GpsFix& fix, std::string_view talker);
std::string encodeRmc(const GpsFix& fix, std::string_view talker);
std::string encodeVtg(const GpsFix& fix, std::string_view talker);

/// UTC time of day and (when known) date of a sentence.
struct NmeaUtc {
  int hour = 0, minute = 0;
  double second = 0.0;
  bool has_date = false;
  int year = 0, month = 0, day = 0;
  /// UTC nanoseconds since 1970-01-01 (needs the date); time of day in ns otherwise.
  std::int64_t unixNs() const;
  std::int64_t timeOfDayNs() const;
};

struct NmeaGga {
  NmeaUtc utc;
  bool has_position = false;
  double latitude_deg = 0.0, longitude_deg = 0.0;
  int quality = 0;  ///< 0 no fix, 1 GPS, 2 DGPS, 4/5 RTK, 6 estimated, 8 simulated
  int satellites = 0;
  std::optional<double> hdop;
  std::optional<double> altitude_msl_m;
  std::optional<double> geoid_separation_m;
};

struct NmeaRmc {
  NmeaUtc utc;  ///< with the date when the sentence has one
  bool status_valid = false;  ///< 'A'
  bool has_position = false;
  double latitude_deg = 0.0, longitude_deg = 0.0;
  std::optional<double> speed_kn;
  std::optional<double> course_deg;
  char mode = 0;  ///< NMEA 2.3 mode indicator (A, D, E, N, ...) or 0 when absent
};

struct NmeaVtg {
  std::optional<double> course_true_deg;
  std::optional<double> speed_kn;
  std::optional<double> speed_kph;
  char mode = 0;
};

/// GSA: the receiver's fix mode and dilutions of precision (no time: it belongs to its epoch).
struct NmeaGsa {
  int fix_mode = 0;  ///< 1 no fix, 2 2D, 3 3D (0 when absent)
  std::optional<double> pdop, hdop, vdop;
};

struct NmeaGll {
  NmeaUtc utc;
  bool has_position = false;
  double latitude_deg = 0.0, longitude_deg = 0.0;
  bool status_valid = false;
};

/// One checksummed sentence. `fields[0]` is the address ("GPGGA"); `type` its last three letters.
struct NmeaSentence {
  std::string raw;  ///< without the line ending
  std::string talker;
  std::string type;
  std::vector<std::string> fields;
  std::optional<NmeaGga> gga;
  std::optional<NmeaRmc> rmc;
  std::optional<NmeaVtg> vtg;
  std::optional<NmeaGll> gll;
  std::optional<NmeaGsa> gsa;
};

/// Physical ranges a decoded field must lie in, or the sentence is rejected ("out of range").
/// Speed: the 1000 kn (515 m/s) limit receivers are built to. Altitude (MSL): the Dead Sea shore to
/// the 18 km receivers may report. DOPs: 99.99 is the largest NMEA can write.
struct NmeaLimits {
  static constexpr double kMaxSpeedKn = 1000.0;
  static constexpr double kMaxSpeedKph = kMaxSpeedKn * 1.852;
  static constexpr double kMinAltitudeM = -1000.0, kMaxAltitudeM = 18000.0;
  static constexpr double kMaxGeoidSeparationM = 200.0;
  static constexpr double kMaxDop = 99.99;
};

/// A rejected line and why.
struct NmeaError {
  std::string line;
  std::string reason;
};

/// Splits a byte stream into sentences (either line ending, reads split anywhere), verifies
/// each checksum and decodes GGA, RMC, VTG, GLL and GSA; other sentences pass through with their
/// fields. A sentence must carry its checksum: one without is rejected as malformed. Every decoded
/// field is range-checked (NmeaLimits; calendar dates must exist: no 31 February): a value outside
/// rejects the whole sentence as "out of range". Every rejection is counted, and by reason.
class NmeaParser {
 public:
  struct Stats {
    std::uint64_t sentences = 0;     ///< accepted (checksum good, fields well formed)
    std::uint64_t bad_checksum = 0;  ///< '*HH' present but wrong
    std::uint64_t malformed = 0;     ///< no checksum, bad characters, bad field syntax
    std::uint64_t too_long = 0;      ///< more than kMaxLine characters without a line end
    std::uint64_t garbage_bytes = 0; ///< bytes outside any '$' ... line end
    std::uint64_t out_of_range = 0;  ///< well formed, but a value outside NmeaLimits or a date that does not exist
    /// Every rejection by its reason with the offending value left out ("RMC: field 7 (speed
    /// knots) is out of range [0, 1000]"): what a receiver gets wrong, and how often.
    std::map<std::string, std::uint64_t> rejected_by_reason;
  };
  static constexpr std::size_t kMaxLine = 120;  ///< NMEA allows 82; proprietary ones run longer

  void feed(std::string_view bytes, std::vector<NmeaSentence>& out, std::vector<NmeaError>* errors = nullptr);
  /// Treats buffered bytes as a complete line (end of a file without a final newline).
  void finish(std::vector<NmeaSentence>& out, std::vector<NmeaError>* errors = nullptr);
  const Stats& stats() const { return stats_; }

  /// Parses one line ("$...*HH"), throwing nothing: nullopt and `why` when it is rejected.
  static std::optional<NmeaSentence> parseLine(std::string_view line, std::string* why);

 private:
  void endLine(std::vector<NmeaSentence>& out, std::vector<NmeaError>* errors);
  void reject(std::vector<NmeaError>* errors, std::string line, std::string why);
  std::string line_;
  bool in_sentence_ = false;
  Stats stats_;
};

/// One epoch's sentences, as NmeaFixAssembler gathers them.
struct NmeaEpoch {
  std::int64_t time_of_day_ns = 0;
  std::optional<NmeaRmc> rmc;
  std::optional<NmeaGga> gga;
  std::optional<NmeaVtg> vtg;
  std::optional<NmeaGsa> gsa;
  std::optional<std::pair<double, double>> position;  ///< latitude, longitude (deg)
  std::string last_type;
  bool handed_out = false;
  bool rmc_before_gga = false;
};

/// Assembles GpsFix values from parsed sentences by epoch, as gpsd does: GGA, RMC, GLL carry the
/// epoch's UTC time of day, and VTG, GSA, GSV (no time) belong to the epoch they follow; sentences
/// that are not a GNSS receiver's (a chartplotter's depth, heading, wind) are ignored. A fix
/// needs the epoch's RMC (status, date, speed); GGA (quality, satellites, HDOP, altitude), VTG
/// (speed and course when RMC lacks them) and GSA (HDOP when GGA lacks it) are merged in whatever
/// order the receiver sends them (u-blox sends RMC before GGA), and the position is the epoch's
/// last valid one (RMC, GGA or GLL), as gpsd reports it. A fix is handed out at the sentence type
/// that ended the previous epoch (learnt: the receiver's cycle ender), else when the next epoch's
/// time arrives (the first epoch, or one that lacks its usual last sentence), or at flush().
/// t_ns is UTC ns since 1970 (map it onto the Tamar clock outside).
class NmeaFixAssembler {
 public:
  struct Stats {
    std::uint64_t epochs = 0;            ///< epochs with an RMC, each handed out as one fix
    std::uint64_t merged_after_rmc = 0;  ///< fixes whose GGA came after their RMC
    std::uint64_t without_gga = 0;       ///< fixes handed out with no GGA in their epoch
    std::uint64_t without_rmc = 0;       ///< epochs dropped because they had no RMC
    std::uint64_t at_next_epoch = 0;     ///< fixes handed out only when the next epoch began (up to 1 s late)
  };
  /// Appends the fixes that `sentence` completes (usually none or one) to `out`.
  void add(const NmeaSentence& sentence, std::vector<GpsFix>& out);
  /// The end of the stream: hands out the pending epoch's fix, if any.
  void flush(std::vector<GpsFix>& out);
  const Stats& stats() const { return stats_; }

 private:
  using Epoch = NmeaEpoch;
  void handOut(Epoch& e, std::vector<GpsFix>& out);
  void close(std::vector<GpsFix>& out);
  std::optional<Epoch> epoch_;
  std::string cycle_ender_;  ///< last sentence type of the previous epoch that had an RMC
  Stats stats_;
};

}  // namespace tamar::wire
