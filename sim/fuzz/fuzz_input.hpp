// Structure-aware fuzzing helpers: the fuzzer's bytes drive a small grammar (which key, which
// kind of value, how many rows) instead of being read as text, so that most inputs are nearly
// valid files and reach deep into the readers. Values come from a table of hostile numbers
// (NaN, inf, huge, negative zero, boundaries) or from the bytes themselves.
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

namespace tamar::fuzz {

/// Consumes the fuzzer's bytes; past the end every read returns 0.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {}
  bool empty() const { return i_ >= n_; }
  std::uint8_t byte() { return i_ < n_ ? p_[i_++] : 0; }
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v = (v << 8) | byte();
    return v;
  }
  double f64() {
    std::uint64_t bits = 0;
    for (int k = 0; k < 8; ++k) bits = (bits << 8) | byte();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  /// One of `n` choices.
  std::size_t pick(std::size_t n) { return n == 0 ? 0 : byte() % n; }

  /// A number as text: hostile specials, small integers, plausible decimals, or raw doubles.
  std::string number() {
    static const char* const kSpecial[] = {"nan", "-nan", "inf", "-inf", "1e308", "-1e308", "1e-320", "-0", "0",
                                           "1",   "-1",   "0.5", "2",    "1e9",   "1e15",   "-5",     "360", "999999999999",
                                           "9223372036854775807", "-9223372036854775808", "1e", ".", "+1", "0x10", ""};
    char buf[64];
    switch (pick(5)) {
      case 0: return kSpecial[pick(sizeof kSpecial / sizeof *kSpecial)];
      case 1: return std::to_string(static_cast<int>(byte()) - 128);
      case 2: std::snprintf(buf, sizeof buf, "%.3f", static_cast<double>(static_cast<std::int32_t>(u32())) / 1000.0); return buf;
      case 3: std::snprintf(buf, sizeof buf, "%.17g", f64()); return buf;
      default: std::snprintf(buf, sizeof buf, "%.9f", static_cast<double>(u32()) / 4294967296.0); return buf;
    }
  }
  /// Raw bytes as a short string (any characters).
  std::string raw(std::size_t max_len) {
    std::string s;
    const std::size_t n = pick(max_len + 1);
    for (std::size_t k = 0; k < n; ++k) s.push_back(static_cast<char>(byte()));
    return s;
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_, i_ = 0;
};

/// An in-memory file with a path (the readers take paths): memfd, no disk.
class MemFile {
 public:
  explicit MemFile(const std::string& text) {
    fd_ = ::memfd_create("tamar-fuzz", 0);
    if (fd_ >= 0 && !text.empty()) {
      const auto w = ::write(fd_, text.data(), text.size());
      (void)w;
    }
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  ~MemFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  MemFile(const MemFile&) = delete;
  MemFile& operator=(const MemFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  int fd_ = -1;
  std::string path_;
};

}  // namespace tamar::fuzz
