// libFuzzer: the SiIMU02 stream decoder on arbitrary bytes. Besides "no crash, no leak, no UB"
// it checks invariants: the result does not depend on how the bytes were split into reads, every
// decoded message re-encodes to a valid message, and the decoder never holds a full message.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "tamar/wire/siimu02.hpp"

using tamar::wire::Siimu02Decoder;
using tamar::wire::Siimu02Message;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t chunk = 1 + data[0] % 97;  // the first byte chooses the read size
  Siimu02Decoder whole, split;
  std::vector<Siimu02Message> a, b;
  whole.push(data + 1, size - 1, a);
  for (std::size_t i = 1; i < size; i += chunk) {
    split.push(data + i, std::min(chunk, size - i), b);
    if (split.pendingBytes() >= tamar::wire::kSiimu02MessageBytes) std::abort();
  }
  // Compare the messages as their encoded bytes: a float compare would call NaN != NaN (the
  // decoder rejects non-finite values, but the invariant must not depend on that to be sound).
  if (a.size() != b.size()) std::abort();
  for (std::size_t i = 0; i < a.size(); ++i)
    if (tamar::wire::encodeSiimu02(a[i]) != tamar::wire::encodeSiimu02(b[i])) std::abort();
  const auto& sa = whole.stats();
  const auto& sb = split.stats();
  if (sa.good != sb.good || sa.bad_checksum != sb.bad_checksum || sa.garbage_bytes != sb.garbage_bytes ||
      sa.count_gaps != sb.count_gaps || sa.missing_messages != sb.missing_messages || sa.non_finite != sb.non_finite)
    std::abort();
  if (sa.good != a.size()) std::abort();
  // Every byte is accounted for: in a good message, in a rejected (non-finite) one, discarded
  // as garbage, or still pending.
  if ((sa.good + sa.non_finite) * tamar::wire::kSiimu02MessageBytes + sa.garbage_bytes + whole.pendingBytes() != size - 1)
    std::abort();
  for (const auto& m : a) {
    for (const auto* triad : {&m.rate_dps, &m.quadrature_dps, &m.resonator_hz, &m.accel_g, &m.temperature_c})
      for (float v : *triad)
        if (!std::isfinite(v)) std::abort();  // no NaN/inf ever leaves the decoder
    const auto bytes = tamar::wire::encodeSiimu02(m);
    if (!tamar::wire::decodeSiimu02(bytes.data())) std::abort();
  }
  return 0;
}
