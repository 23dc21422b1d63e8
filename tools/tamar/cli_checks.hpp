// CLI11 validators for the numbers and paths every `tamar` command takes. CLI11's own
// PositiveNumber and Range let NaN through (every comparison with NaN is false); these reject it.
#pragma once

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

namespace tamar::tools {

/// The option's text as a finite double, or an error for CLI11.
inline std::string finiteNumberCheck(const std::string& text, const std::function<std::string(double)>& range) {
  double v = 0.0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size()) return "'" + text + "' is not a number";
  if (!std::isfinite(v)) return "'" + text + "' is not finite";
  return range(v);
}

/// A finite number (times, offsets).
inline CLI::Validator finiteNumber() {
  return CLI::Validator([](std::string& s) { return finiteNumberCheck(s, [](double) { return std::string(); }); },
                        "FINITE");
}
/// A finite number > 0 (rates, periods, lengths).
inline CLI::Validator positiveFinite() {
  return CLI::Validator(
      [](std::string& s) { return finiteNumberCheck(s, [](double v) { return v > 0 ? std::string() : std::string("must be > 0"); }); },
      "POSITIVE");
}
/// A finite number >= 0 (durations, delays).
inline CLI::Validator nonNegativeFinite() {
  return CLI::Validator(
      [](std::string& s) { return finiteNumberCheck(s, [](double v) { return v >= 0 ? std::string() : std::string("must be >= 0"); }); },
      "NONNEGATIVE");
}
/// A probability in [0, 1].
inline CLI::Validator probability() {
  return CLI::Validator([](std::string& s) {
    return finiteNumberCheck(s, [](double v) { return v >= 0 && v <= 1 ? std::string() : std::string("must be in [0, 1]"); });
  },
                        "PROBABILITY");
}
/// A non-empty path or name (`--out ''` would write nothing where the user looks).
inline CLI::Validator nonEmpty() {
  return CLI::Validator([](std::string& s) { return s.empty() ? std::string("must not be empty") : std::string(); },
                        "NONEMPTY");
}

/// A seed: a decimal integer in [0, 2^64), without leading zeros (`tamar montecarlo`'s run seeds
/// use the whole range). CLI11's own integer conversion (2.1) clamps a number out of range to the
/// largest one without a word (a run of another seed), wraps `-1` for unsigned options, and reads
/// `010` as octal; so seeds are taken as text, checked here, and converted by seedFrom().
inline std::optional<std::uint64_t> parseSeed(const std::string& text, std::string& why) {
  std::uint64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec == std::errc::invalid_argument || (r.ec == std::errc() && r.ptr != text.data() + text.size()))
    why = "'" + text + "' is not a seed (a decimal integer >= 0)";
  else if (r.ec == std::errc::result_out_of_range) why = "'" + text + "' is larger than a seed can be (2^64 - 1)";
  else if (text.size() > 1 && text[0] == '0') why = "'" + text + "': a seed has no leading zeros";
  else return v;
  return std::nullopt;
}
inline std::string seedCheck(const std::string& text) {
  std::string why;
  parseSeed(text, why);
  return why;
}
inline CLI::Validator seedNumber() {
  return CLI::Validator([](std::string& s) { return seedCheck(s); }, "SEED");
}
/// The seed of an option's text; nullopt when the option was not given (empty). Text that
/// seedCheck refuses throws std::invalid_argument (seedNumber() refuses it earlier, with the option's name).
inline std::optional<std::uint64_t> seedFrom(const std::string& text) {
  if (text.empty()) return std::nullopt;
  std::string why;
  const auto v = parseSeed(text, why);
  if (!v) throw std::invalid_argument(why);
  return v;
}

}  // namespace tamar::tools
