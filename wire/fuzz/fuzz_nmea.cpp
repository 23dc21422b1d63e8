// libFuzzer: the NMEA parser on arbitrary bytes. Invariants: the result does not depend on how
// the bytes were split, every accepted sentence parses again to the same fields, and every
// rejected line carries a reason.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "tamar/wire/nmea.hpp"

using tamar::wire::NmeaError;
using tamar::wire::NmeaParser;
using tamar::wire::NmeaSentence;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  const std::size_t cut = text.empty() ? 0 : data[0] % (text.size() + 1);
  NmeaParser whole, split;
  std::vector<NmeaSentence> a, b;
  std::vector<NmeaError> ea, eb;
  whole.feed(text, a, &ea);
  whole.finish(a, &ea);
  split.feed(text.substr(0, cut), b, &eb);
  split.feed(text.substr(cut), b, &eb);
  split.finish(b, &eb);
  if (a.size() != b.size() || ea.size() != eb.size()) std::abort();
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].raw != b[i].raw || a[i].fields != b[i].fields) std::abort();
    std::string why;
    const auto again = NmeaParser::parseLine(a[i].raw, &why);
    if (!again || again->fields != a[i].fields) std::abort();
  }
  for (const auto& e : ea)
    if (e.reason.empty()) std::abort();
  const auto& s = whole.stats();
  if (s.sentences != a.size() || s.bad_checksum + s.malformed + s.too_long + s.out_of_range != ea.size()) std::abort();
  std::uint64_t by_reason = 0;
  for (const auto& [why, n] : s.rejected_by_reason) by_reason += n;
  if (by_reason != ea.size()) std::abort();
  // Every fix the epoch assembler hands out is physically sane (finite, in range), and the
  // split does not change them.
  tamar::wire::NmeaFixAssembler fa, fb;
  std::vector<tamar::GpsFix> xa, xb;
  for (const auto& x : a) fa.add(x, xa);
  fa.flush(xa);
  for (const auto& x : b) fb.add(x, xb);
  fb.flush(xb);
  if (xa.size() != xb.size()) std::abort();
  for (std::size_t i = 0; i < xa.size(); ++i) {
    const auto& f = xa[i];
    if (f.t_ns != xb[i].t_ns || f.latitude_deg != xb[i].latitude_deg || f.altitude_m != xb[i].altitude_m) std::abort();
    if (!std::isfinite(f.latitude_deg) || std::fabs(f.latitude_deg) > 90 || !std::isfinite(f.longitude_deg) ||
        std::fabs(f.longitude_deg) > 180 || !std::isfinite(f.altitude_m) || std::fabs(f.altitude_m) > 20000 ||
        !(f.speed_over_ground_mps >= 0 && f.speed_over_ground_mps <= 1000.001 * tamar::wire::kMetresPerSecondPerKnot) ||
        !(f.course_over_ground_deg >= 0 && f.course_over_ground_deg < 360) || !(f.hdop >= 0 && f.hdop <= 99.99) ||
        f.satellites < 0 || f.satellites > 99)
      std::abort();
  }
  return 0;
}
