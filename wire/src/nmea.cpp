#include "tamar/wire/nmea.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace tamar::wire {
namespace {

constexpr std::int64_t kNsPerDay = 86'400LL * 1'000'000'000LL;

struct UtcParts {
  int year, month, day, hour, minute, centisecond_of_minute;
};

// UTC ns since 1970 -> calendar parts, rounded to the centisecond NMEA carries.
UtcParts splitUtc(std::int64_t utc_ns) {
  const std::int64_t cs = (utc_ns >= 0 ? utc_ns + 5'000'000 : utc_ns - 5'000'000) / 10'000'000;  // centiseconds
  std::int64_t days = cs / 8'640'000;
  std::int64_t cs_of_day = cs % 8'640'000;
  if (cs_of_day < 0) {
    cs_of_day += 8'640'000;
    --days;
  }
  const std::chrono::year_month_day ymd{std::chrono::sys_days{std::chrono::days{days}}};
  UtcParts p{};
  p.year = static_cast<int>(ymd.year());
  p.month = static_cast<int>(static_cast<unsigned>(ymd.month()));
  p.day = static_cast<int>(static_cast<unsigned>(ymd.day()));
  p.hour = static_cast<int>(cs_of_day / 360'000);
  p.minute = static_cast<int>((cs_of_day / 6'000) % 60);
  p.centisecond_of_minute = static_cast<int>(cs_of_day % 6'000);
  return p;
}

std::string timeField(const UtcParts& p) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%02d%02d%02d.%02d", p.hour, p.minute, p.centisecond_of_minute / 100,
                p.centisecond_of_minute % 100);
  return buf;
}

std::string dateField(const UtcParts& p) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%02d%02d%02d", p.day, p.month, p.year % 100);
  return buf;
}

// Latitude "ddmm.mmmmm,N" or longitude "dddmm.mmmmm,E", rounded to 1e-5 minute (about 2 cm).
std::string angleFields(double deg, bool is_latitude) {
  const bool negative = deg < 0.0;
  const auto units = static_cast<std::int64_t>(std::llround(std::fabs(deg) * 60.0 * 1e5));
  const std::int64_t whole_deg = units / 6'000'000;
  const std::int64_t rem = units % 6'000'000;  // in 1e-5 minutes
  char buf[32];
  std::snprintf(buf, sizeof buf, is_latitude ? "%02lld%02lld.%05lld,%c" : "%03lld%02lld.%05lld,%c",
                static_cast<long long>(whole_deg), static_cast<long long>(rem / 100'000),
                static_cast<long long>(rem % 100'000),
                is_latitude ? (negative ? 'S' : 'N') : (negative ? 'W' : 'E'));
  return buf;
}

std::string fixed(double v, int decimals) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string shortNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string finishSentence(const std::string& body) {
  char tail[8];
  std::snprintf(tail, sizeof tail, "*%02X\r\n", nmeaChecksum(body));
  return "$" + body + tail;
}

double wrapCourse(double deg) {
  double c = std::fmod(deg, 360.0);
  if (c < 0) c += 360.0;
  if (c >= 360.0) c = 0.0;
  return c;
}

// ---- parsing helpers ------------------------------------------------------------------------

bool parseDouble(std::string_view s, double& v) {
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (*b == '+') ++b;
  auto [ptr, ec] = std::from_chars(b, e, v);
  return ec == std::errc() && ptr == e && std::isfinite(v);
}

bool parseInt(std::string_view s, int& v) {
  if (s.empty()) return false;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && ptr == s.data() + s.size();
}

std::string fieldName(std::size_t index, const char* what) {
  return "field " + std::to_string(index) + " (" + what + ")";
}

// "hhmmss" or "hhmmss.sss"
bool parseTime(std::string_view s, NmeaUtc& utc) {
  if (s.size() < 6) return false;
  int h = 0, m = 0;
  double sec = 0;
  if (!parseInt(s.substr(0, 2), h) || !parseInt(s.substr(2, 2), m) || !parseDouble(s.substr(4), sec)) return false;
  if (h < 0 || h > 23 || m < 0 || m > 59 || sec < 0 || sec >= 61.0) return false;
  utc.hour = h;
  utc.minute = m;
  utc.second = sec;
  return true;
}

// "ddmmyy"
bool parseDate(std::string_view s, NmeaUtc& utc) {
  if (s.size() != 6) return false;
  int d = 0, mo = 0, y = 0;
  if (!parseInt(s.substr(0, 2), d) || !parseInt(s.substr(2, 2), mo) || !parseInt(s.substr(4, 2), y)) return false;
  if (d < 1 || d > 31 || mo < 1 || mo > 12 || y < 0) return false;
  const int year = y < 80 ? 2000 + y : 1900 + y;  // the two-digit year pivot gpsd and most readers use
  // The day must exist in its month (no 31 February silently becoming 3 March).
  if (!std::chrono::year_month_day{std::chrono::year{year}, std::chrono::month{static_cast<unsigned>(mo)},
                                   std::chrono::day{static_cast<unsigned>(d)}}
           .ok())
    return false;
  utc.day = d;
  utc.month = mo;
  utc.year = year;
  utc.has_date = true;
  return true;
}

// ddmm.mmmm (latitude, deg_digits 2) or dddmm.mmmm (longitude, deg_digits 3) plus hemisphere.
bool parseAngle(std::string_view value, std::string_view hemi, int deg_digits, double& deg) {
  const auto dot = value.find('.');
  const std::size_t int_len = dot == std::string_view::npos ? value.size() : dot;
  // Some receivers drop leading zeros; the minutes always take the last two integer digits.
  if (int_len < 3 || int_len > static_cast<std::size_t>(deg_digits + 2)) return false;
  int d = 0;
  double minutes = 0;
  if (!parseInt(value.substr(0, int_len - 2), d) || !parseDouble(value.substr(int_len - 2), minutes)) return false;
  if (minutes < 0 || minutes >= 60.0) return false;
  deg = d + minutes / 60.0;
  const double limit = deg_digits == 2 ? 90.0 : 180.0;
  if (deg > limit) return false;
  if (deg_digits == 2 && hemi == "S") deg = -deg;
  else if (deg_digits == 3 && hemi == "W") deg = -deg;
  else if (!((deg_digits == 2 && hemi == "N") || (deg_digits == 3 && hemi == "E"))) return false;
  return true;
}

using Fields = std::vector<std::string>;

const std::string& field(const Fields& f, std::size_t i) {
  static const std::string empty;
  return i < f.size() ? f[i] : empty;
}

bool optionalDouble(const Fields& f, std::size_t i, const char* what, std::optional<double>& out, std::string* why) {
  const std::string& s = field(f, i);
  if (s.empty()) return true;
  double v = 0;
  if (!parseDouble(s, v)) {
    if (why) *why = fieldName(i, what) + " '" + s + "' is not a number";
    return false;
  }
  out = v;
  return true;
}

// A number that must lie in [lo, hi]: "not a number" and "out of range" are different reasons.
bool rangedDouble(const Fields& f, std::size_t i, const char* what, double lo, double hi, std::optional<double>& out,
                  std::string* why) {
  std::optional<double> v;
  if (!optionalDouble(f, i, what, v, why)) return false;
  if (v && !(*v >= lo && *v <= hi)) {
    if (why) *why = fieldName(i, what) + " '" + field(f, i) + "' is out of range [" + shortNumber(lo) + ", " + shortNumber(hi) + "]";
    return false;
  }
  out = v;
  return true;
}

bool position(const Fields& f, std::size_t i, bool& has, double& lat, double& lon, std::string* why) {
  const std::string& la = field(f, i);
  const std::string& ns = field(f, i + 1);
  const std::string& lo = field(f, i + 2);
  const std::string& ew = field(f, i + 3);
  if (la.empty() && lo.empty()) {
    has = false;
    return true;
  }
  if (!parseAngle(la, ns, 2, lat)) {
    if (why) *why = fieldName(i, "latitude") + " '" + la + "," + ns + "' is not ddmm.mmmm,N|S";
    return false;
  }
  if (!parseAngle(lo, ew, 3, lon)) {
    if (why) *why = fieldName(i + 2, "longitude") + " '" + lo + "," + ew + "' is not dddmm.mmmm,E|W";
    return false;
  }
  has = true;
  return true;
}

bool timeOf(const Fields& f, std::size_t i, NmeaUtc& utc, std::string* why) {
  const std::string& s = field(f, i);
  if (s.empty()) return true;
  if (!parseTime(s, utc)) {
    if (why) *why = fieldName(i, "UTC time") + " '" + s + "' is not hhmmss.ss";
    return false;
  }
  return true;
}

bool decodeGga(const Fields& f, NmeaGga& g, std::string* why) {
  if (f.size() < 10) {
    if (why) *why = "GGA has " + std::to_string(f.size() - 1) + " fields, needs at least 9";
    return false;
  }
  if (!timeOf(f, 1, g.utc, why) || !position(f, 2, g.has_position, g.latitude_deg, g.longitude_deg, why)) return false;
  if (!field(f, 6).empty() && (!parseInt(field(f, 6), g.quality) || g.quality < 0 || g.quality > 9)) {
    if (why) *why = fieldName(6, "fix quality") + " '" + field(f, 6) + "' is not 0-9";
    return false;
  }
  if (!field(f, 7).empty() && (!parseInt(field(f, 7), g.satellites) || g.satellites < 0 || g.satellites > 99)) {
    if (why) *why = fieldName(7, "satellites") + " '" + field(f, 7) + "' is not 0-99";
    return false;
  }
  using L = NmeaLimits;
  return rangedDouble(f, 8, "HDOP", 0.0, L::kMaxDop, g.hdop, why) &&
         rangedDouble(f, 9, "altitude", L::kMinAltitudeM, L::kMaxAltitudeM, g.altitude_msl_m, why) &&
         rangedDouble(f, 11, "geoid separation", -L::kMaxGeoidSeparationM, L::kMaxGeoidSeparationM,
                      g.geoid_separation_m, why);
}

bool decodeRmc(const Fields& f, NmeaRmc& r, std::string* why) {
  if (f.size() < 10) {
    if (why) *why = "RMC has " + std::to_string(f.size() - 1) + " fields, needs at least 9";
    return false;
  }
  if (!timeOf(f, 1, r.utc, why)) return false;
  const std::string& st = field(f, 2);
  if (st != "A" && st != "V") {
    if (why) *why = fieldName(2, "status") + " '" + st + "' is not A or V";
    return false;
  }
  r.status_valid = st == "A";
  if (!position(f, 3, r.has_position, r.latitude_deg, r.longitude_deg, why)) return false;
  if (!rangedDouble(f, 7, "speed knots", 0.0, NmeaLimits::kMaxSpeedKn, r.speed_kn, why) ||
      !rangedDouble(f, 8, "course", 0.0, 360.0, r.course_deg, why))
    return false;
  if (!field(f, 9).empty() && !parseDate(field(f, 9), r.utc)) {
    if (why) *why = fieldName(9, "date") + " '" + field(f, 9) + "' is out of range: not a ddmmyy date that exists";
    return false;
  }
  if (field(f, 12).size() == 1) r.mode = field(f, 12)[0];
  return true;
}

bool decodeVtg(const Fields& f, NmeaVtg& v, std::string* why) {
  if (f.size() >= 9 && field(f, 2) == "T") {  // NMEA 2.x: course,T,mag,M,kn,N,kph,K[,mode]
    if (!rangedDouble(f, 1, "course true", 0.0, 360.0, v.course_true_deg, why) ||
        !rangedDouble(f, 5, "speed knots", 0.0, NmeaLimits::kMaxSpeedKn, v.speed_kn, why) ||
        !rangedDouble(f, 7, "speed km/h", 0.0, NmeaLimits::kMaxSpeedKph, v.speed_kph, why))
      return false;
    if (field(f, 9).size() == 1) v.mode = field(f, 9)[0];
    return true;
  }
  if (f.size() == 5) {  // NMEA 1.x: course true, course magnetic, kn, km/h
    return rangedDouble(f, 1, "course true", 0.0, 360.0, v.course_true_deg, why) &&
           rangedDouble(f, 3, "speed knots", 0.0, NmeaLimits::kMaxSpeedKn, v.speed_kn, why) &&
           rangedDouble(f, 4, "speed km/h", 0.0, NmeaLimits::kMaxSpeedKph, v.speed_kph, why);
  }
  if (why) *why = "VTG layout not recognised (" + std::to_string(f.size() - 1) + " fields)";
  return false;
}

bool decodeGll(const Fields& f, NmeaGll& g, std::string* why) {
  if (f.size() < 7) {
    if (why) *why = "GLL has " + std::to_string(f.size() - 1) + " fields, needs at least 6";
    return false;
  }
  if (!position(f, 1, g.has_position, g.latitude_deg, g.longitude_deg, why) || !timeOf(f, 5, g.utc, why)) return false;
  g.status_valid = field(f, 6) == "A";
  return true;
}

// $--GSA,mode1,mode2,sv1..sv12,PDOP,HDOP,VDOP[,system id]
bool decodeGsa(const Fields& f, NmeaGsa& g, std::string* why) {
  if (f.size() < 18) {
    if (why) *why = "GSA has " + std::to_string(f.size() - 1) + " fields, needs at least 17";
    return false;
  }
  if (!field(f, 2).empty() && (!parseInt(field(f, 2), g.fix_mode) || g.fix_mode < 1 || g.fix_mode > 3)) {
    if (why) *why = fieldName(2, "fix mode") + " '" + field(f, 2) + "' is out of range [1, 3]";
    return false;
  }
  return rangedDouble(f, 15, "PDOP", 0.0, NmeaLimits::kMaxDop, g.pdop, why) &&
         rangedDouble(f, 16, "HDOP", 0.0, NmeaLimits::kMaxDop, g.hdop, why) &&
         rangedDouble(f, 17, "VDOP", 0.0, NmeaLimits::kMaxDop, g.vdop, why);
}

// The reason without the offending value (the text between the first " '" and its closing "'"),
// so that rejections can be counted by reason.
std::string reasonKey(const std::string& why) {
  if (why.rfind("checksum mismatch", 0) == 0) return "checksum mismatch";
  if (why.find("character 0x") != std::string::npos) return "character not allowed in a sentence";
  const auto a = why.find(" '");
  if (a == std::string::npos) return why;
  auto b = why.find("' ", a + 2);
  if (b == std::string::npos) b = why.rfind('\'');
  if (b == std::string::npos || b <= a + 1) return why;
  return why.substr(0, a) + why.substr(b + 1);
}

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

}  // namespace

void NmeaEncodeOptions::validate() const {
  if (talker.size() != 2 || !std::isupper(static_cast<unsigned char>(talker[0])) ||
      !std::isupper(static_cast<unsigned char>(talker[1])))
    throw std::invalid_argument("NmeaEncodeOptions.talker: '" + talker + "' is not two upper-case letters");
  if (!std::isfinite(geoid_separation_m) || std::fabs(geoid_separation_m) > 200.0)
    throw std::invalid_argument("NmeaEncodeOptions.geoid_separation_m: must be within +-200 m");
}

std::uint8_t nmeaChecksum(std::string_view body) {
  std::uint8_t c = 0;
  for (char ch : body) c = static_cast<std::uint8_t>(c ^ static_cast<std::uint8_t>(ch));
  return c;
}

std::string encodeGga(const GpsFix& fix, const NmeaEncodeOptions& o) {
  o.validate();
  const UtcParts t = splitUtc(o.utc_ns_at_t0 + fix.t_ns);
  std::string b = o.talker + "GGA," + timeField(t) + ",";
  if (fix.fix_valid && fix.quality != GpsQuality::kNoFix) {
    char sats[8];
    std::snprintf(sats, sizeof sats, "%02d", std::clamp(fix.satellites, 0, 99));
    b += angleFields(fix.latitude_deg, true) + "," + angleFields(fix.longitude_deg, false) + "," +
         std::to_string(static_cast<int>(fix.quality)) + "," + sats + "," + fixed(fix.hdop, 1) + "," +
         fixed(fix.altitude_m - o.geoid_separation_m, 2) + ",M," + fixed(o.geoid_separation_m, 1) + ",M,,";
  } else {
    b += ",,,,0,00,99.9,,M,,M,,";
  }
  return finishSentence(b);
}

std::string encodeRmc(const GpsFix& fix, const NmeaEncodeOptions& o) {
  o.validate();
  const UtcParts t = splitUtc(o.utc_ns_at_t0 + fix.t_ns);
  std::string b = o.talker + "RMC," + timeField(t) + ",";
  if (fix.fix_valid) {
    b += "A," + angleFields(fix.latitude_deg, true) + "," + angleFields(fix.longitude_deg, false) + "," +
         fixed(fix.speed_over_ground_mps / kMetresPerSecondPerKnot, 2) + "," +
         fixed(wrapCourse(fix.course_over_ground_deg), 1) + "," + dateField(t) + ",,,A";
  } else {
    b += "V,,,,,,," + dateField(t) + ",,,N";
  }
  return finishSentence(b);
}

std::string encodeVtg(const GpsFix& fix, const NmeaEncodeOptions& o) {
  o.validate();
  std::string b = o.talker + "VTG,";
  if (fix.fix_valid) {
    b += fixed(wrapCourse(fix.course_over_ground_deg), 1) + ",T,,M," +
         fixed(fix.speed_over_ground_mps / kMetresPerSecondPerKnot, 2) + ",N," +
         fixed(fix.speed_over_ground_mps * 3.6, 2) + ",K,A";
  } else {
    b += ",T,,M,,N,,K,N";
  }
  return finishSentence(b);
}

namespace {
NmeaEncodeOptions withTalker(std::string_view talker) {
  NmeaEncodeOptions o;
  o.talker = std::string(talker);
  return o;
}
}  // namespace

std::string encodeGga(const GpsFix& fix, std::string_view talker) { return encodeGga(fix, withTalker(talker)); }
std::string encodeRmc(const GpsFix& fix, std::string_view talker) { return encodeRmc(fix, withTalker(talker)); }
std::string encodeVtg(const GpsFix& fix, std::string_view talker) { return encodeVtg(fix, withTalker(talker)); }

std::int64_t NmeaUtc::timeOfDayNs() const {
  return (static_cast<std::int64_t>(hour) * 3600 + minute * 60) * 1'000'000'000LL + std::llround(second * 1e9);
}

std::int64_t NmeaUtc::unixNs() const {
  if (!has_date) return timeOfDayNs();
  const std::chrono::year_month_day ymd{std::chrono::year{year}, std::chrono::month{static_cast<unsigned>(month)},
                                        std::chrono::day{static_cast<unsigned>(day)}};
  const auto days = std::chrono::sys_days{ymd}.time_since_epoch().count();
  return static_cast<std::int64_t>(days) * kNsPerDay + timeOfDayNs();
}

std::optional<NmeaSentence> NmeaParser::parseLine(std::string_view line, std::string* why) {
  auto fail = [&](std::string reason) -> std::optional<NmeaSentence> {
    if (why) *why = std::move(reason);
    return std::nullopt;
  };
  while (!line.empty() && (line.back() == '\r' || line.back() == '\n')) line.remove_suffix(1);
  if (line.empty() || (line[0] != '$' && line[0] != '!')) return fail("does not start with '$' or '!'");
  const auto star = line.rfind('*');
  if (star == std::string_view::npos) return fail("no '*' checksum");
  if (line.size() != star + 3) return fail("checksum must be exactly two hex digits after '*'");
  const int hi = hexValue(line[star + 1]);
  const int lo = hexValue(line[star + 2]);
  if (hi < 0 || lo < 0) return fail("checksum '" + std::string(line.substr(star + 1)) + "' is not hex");
  const std::string_view body = line.substr(1, star - 1);
  for (char c : body) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u > 0x7E || c == '$' || c == '*')
      return fail("character 0x" + std::to_string(static_cast<int>(u)) + " not allowed in a sentence");
  }
  const std::uint8_t sum = nmeaChecksum(body);
  if (sum != hi * 16 + lo) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "checksum mismatch: sentence says %02X, computed %02X", hi * 16 + lo, sum);
    return fail(buf);
  }
  NmeaSentence s;
  s.raw = std::string(line);
  std::size_t start = 0;
  while (true) {
    const auto comma = body.find(',', start);
    s.fields.emplace_back(body.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  const std::string& addr = s.fields[0];
  for (char c : addr)
    if (!std::isupper(static_cast<unsigned char>(c)) && !std::isdigit(static_cast<unsigned char>(c)))
      return fail("address '" + addr + "' is not upper-case letters and digits");
  if (!addr.empty() && addr[0] == 'P') {
    s.talker = "P";
    s.type = addr.substr(1);
  } else if (addr.size() == 5) {
    s.talker = addr.substr(0, 2);
    s.type = addr.substr(2);
  } else {
    return fail("address '" + addr + "' is not talker (2) + type (3)");
  }
  std::string reason;
  if (s.type == "GGA") {
    NmeaGga g;
    if (!decodeGga(s.fields, g, &reason)) return fail("GGA: " + reason);
    s.gga = g;
  } else if (s.type == "RMC") {
    NmeaRmc r;
    if (!decodeRmc(s.fields, r, &reason)) return fail("RMC: " + reason);
    s.rmc = r;
  } else if (s.type == "VTG") {
    NmeaVtg v;
    if (!decodeVtg(s.fields, v, &reason)) return fail("VTG: " + reason);
    s.vtg = v;
  } else if (s.type == "GLL") {
    NmeaGll g;
    if (!decodeGll(s.fields, g, &reason)) return fail("GLL: " + reason);
    s.gll = g;
  } else if (s.type == "GSA") {
    NmeaGsa g;
    if (!decodeGsa(s.fields, g, &reason)) return fail("GSA: " + reason);
    s.gsa = g;
  }
  return s;
}

void NmeaParser::endLine(std::vector<NmeaSentence>& out, std::vector<NmeaError>* errors) {
  in_sentence_ = false;
  std::string why;
  auto s = parseLine(line_, &why);
  if (s) {
    ++stats_.sentences;
    out.push_back(std::move(*s));
  } else {
    reject(errors, line_, why);
  }
  line_.clear();
}

void NmeaParser::reject(std::vector<NmeaError>* errors, std::string line, std::string why) {
  if (why.rfind("checksum mismatch", 0) == 0) ++stats_.bad_checksum;
  else if (why.find("out of range") != std::string::npos) ++stats_.out_of_range;
  else if (why.rfind("longer than", 0) == 0) ++stats_.too_long;
  else ++stats_.malformed;
  ++stats_.rejected_by_reason[reasonKey(why)];
  if (errors) errors->push_back({std::move(line), std::move(why)});
}

void NmeaParser::feed(std::string_view bytes, std::vector<NmeaSentence>& out, std::vector<NmeaError>* errors) {
  for (char c : bytes) {
    if (c == '$' || c == '!') {
      if (in_sentence_) reject(errors, line_, "truncated: a new sentence started before the line ended");
      line_.assign(1, c);
      in_sentence_ = true;
    } else if (c == '\r' || c == '\n') {
      if (in_sentence_) endLine(out, errors);
    } else if (in_sentence_) {
      line_.push_back(c);
      if (line_.size() > kMaxLine) {
        reject(errors, line_, "longer than " + std::to_string(kMaxLine) + " characters");
        line_.clear();
        in_sentence_ = false;
      }
    } else {
      ++stats_.garbage_bytes;
    }
  }
}

void NmeaParser::finish(std::vector<NmeaSentence>& out, std::vector<NmeaError>* errors) {
  if (in_sentence_) endLine(out, errors);
}

namespace {
std::optional<std::int64_t> epochTime(const NmeaSentence& s) {
  // An empty time field leaves 00:00:00; only a sentence whose time field is filled opens an epoch.
  if (s.gga && s.fields.size() > 1 && !s.fields[1].empty()) return s.gga->utc.timeOfDayNs();
  if (s.rmc && s.fields.size() > 1 && !s.fields[1].empty()) return s.rmc->utc.timeOfDayNs();
  if (s.gll && s.fields.size() > 5 && !s.fields[5].empty()) return s.gll->utc.timeOfDayNs();
  return std::nullopt;
}
}  // namespace

// The sentences of a GNSS receiver's epoch. Others (a chartplotter's depth, heading, wind, from
// other talkers) are interleaved at their own rates and neither join nor end an epoch.
bool isEpochSentence(const std::string& type) {
  static const char* const kTypes[] = {"GGA", "RMC", "GLL", "GSA", "GSV", "VTG", "ZDA", "GNS", "GST", "GBS"};
  for (const char* t : kTypes)
    if (type == t) return true;
  return false;
}

void NmeaFixAssembler::add(const NmeaSentence& s, std::vector<GpsFix>& out) {
  if (!isEpochSentence(s.type)) return;
  const auto t = epochTime(s);
  if (t && epoch_ && std::llabs(*t - epoch_->time_of_day_ns) >= 1'000'000) close(out);  // the next epoch began
  if (t && !epoch_) {
    epoch_.emplace();
    epoch_->time_of_day_ns = *t;
  }
  if (!epoch_) return;  // nothing timed yet: untimed sentences have no epoch to join
  Epoch& e = *epoch_;
  if (s.rmc) {
    e.rmc = s.rmc;
    e.rmc_before_gga = !e.gga;
  }
  if (s.gga) e.gga = s.gga;
  if (s.vtg) e.vtg = s.vtg;
  if (s.gsa) e.gsa = s.gsa;
  // The position: the last valid one of the epoch, as gpsd reports it (some receivers repeat the
  // previous epoch's position in RMC and give the new one in GGA and GLL).
  if (s.rmc && s.rmc->status_valid && s.rmc->has_position) e.position = {s.rmc->latitude_deg, s.rmc->longitude_deg};
  if (s.gga && s.gga->quality > 0 && s.gga->has_position) e.position = {s.gga->latitude_deg, s.gga->longitude_deg};
  if (s.gll && s.gll->status_valid && s.gll->has_position) e.position = {s.gll->latitude_deg, s.gll->longitude_deg};
  e.last_type = s.type;
  if (!e.handed_out && e.rmc && !cycle_ender_.empty() && s.type == cycle_ender_) handOut(e, out);
}

void NmeaFixAssembler::flush(std::vector<GpsFix>& out) { close(out); }

void NmeaFixAssembler::close(std::vector<GpsFix>& out) {
  if (!epoch_) return;
  if (epoch_->rmc) cycle_ender_ = epoch_->last_type;
  if (!epoch_->handed_out) {
    if (epoch_->rmc) {
      handOut(*epoch_, out);
      ++stats_.at_next_epoch;
    } else {
      ++stats_.without_rmc;
    }
  }
  epoch_.reset();
}

void NmeaFixAssembler::handOut(Epoch& e, std::vector<GpsFix>& out) {
  const NmeaRmc& r = *e.rmc;
  GpsFix fix;
  fix.t_ns = r.utc.unixNs();
  fix.fix_valid = r.status_valid && r.has_position && e.position.has_value();
  if (e.position) {
    fix.latitude_deg = e.position->first;
    fix.longitude_deg = e.position->second;
  }
  std::optional<double> speed_kn = r.speed_kn, course_deg = r.course_deg;
  if (e.vtg && !speed_kn) {
    if (e.vtg->speed_kn) speed_kn = e.vtg->speed_kn;
    else if (e.vtg->speed_kph) speed_kn = *e.vtg->speed_kph / 1.852;
  }
  if (e.vtg && !course_deg) course_deg = e.vtg->course_true_deg;
  fix.speed_over_ground_mps = speed_kn.value_or(0.0) * kMetresPerSecondPerKnot;
  fix.course_over_ground_deg = wrapCourse(course_deg.value_or(0.0));
  fix.quality = fix.fix_valid ? GpsQuality::kGps : GpsQuality::kNoFix;
  if (e.gga) {
    const NmeaGga& g = *e.gga;
    if (fix.fix_valid && g.quality > 0) fix.quality = static_cast<GpsQuality>(g.quality);
    fix.satellites = g.satellites;
    if (g.hdop) fix.hdop = *g.hdop;
    if (g.altitude_msl_m) fix.altitude_m = *g.altitude_msl_m + g.geoid_separation_m.value_or(0.0);
    if (e.rmc_before_gga) ++stats_.merged_after_rmc;
  } else {
    ++stats_.without_gga;
  }
  if ((!e.gga || !e.gga->hdop) && e.gsa && e.gsa->hdop) fix.hdop = *e.gsa->hdop;
  e.handed_out = true;
  ++stats_.epochs;
  out.push_back(fix);
}

}  // namespace tamar::wire
