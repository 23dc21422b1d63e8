// libFuzzer: the NMEA parser on arbitrary bytes. Invariants: the result does not depend on how
// the bytes were split, every accepted sentence parses again to the same fields, and every
// rejected line carries a reason.
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "tamar/sim/nmea.hpp"

using tamar::sim::NmeaError;
using tamar::sim::NmeaParser;
using tamar::sim::NmeaSentence;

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
  if (s.sentences != a.size() || s.bad_checksum + s.malformed + s.too_long != ea.size()) std::abort();
  return 0;
}
