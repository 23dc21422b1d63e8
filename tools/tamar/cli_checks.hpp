// CLI11 validators for the numbers and paths every `tamar` command takes. CLI11's own
// PositiveNumber and Range let NaN through (every comparison with NaN is false); these reject it.
#pragma once

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <functional>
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

}  // namespace tamar::tools
