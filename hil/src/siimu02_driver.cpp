#include "tamar/hil/siimu02_driver.hpp"

#include "tamar/hil/recording.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

namespace tamar::hil {

void CountClockOptions::validate() const {
  if (period_ns <= 0) throw std::invalid_argument("CountClockOptions.period_ns: must be > 0");
  if (!(max_drift_ppm >= 0.0) || max_drift_ppm > 1e5)
    throw std::invalid_argument("CountClockOptions.max_drift_ppm: must be in [0, 1e5]");
}

CountClock::CountClock(const CountClockOptions& options) : options_(options) { options_.validate(); }

TimeNs CountClock::stamp(std::uint64_t sequence, TimeNs arrival_ns) {
  const TimeNs nominal_ns = static_cast<TimeNs>(sequence) * options_.period_ns;
  const TimeNs sample_offset_ns = arrival_ns - nominal_ns;
  if (!have_) {
    offset_ns_ = sample_offset_ns;
    have_ = true;
  } else {
    // Leak the minimum upward by the allowed drift over the elapsed device time, then take the min.
    const std::uint64_t elapsed = sequence > last_sequence_ ? sequence - last_sequence_ : 0;
    const double leak_ns =
        static_cast<double>(elapsed) * static_cast<double>(options_.period_ns) * options_.max_drift_ppm * 1e-6;
    offset_ns_ = std::min(offset_ns_ + static_cast<TimeNs>(leak_ns), sample_offset_ns);
  }
  last_sequence_ = std::max(last_sequence_, sequence);
  return nominal_ns + offset_ns_;
}

Siimu02Status decodeSiimu02Status(std::uint16_t word) {
  Siimu02Status s;
  s.raw = word;
  auto bit = [word](int b) { return ((word >> b) & 1U) != 0; };
  for (int i = 0; i < 3; ++i) {
    s.gyro_check[i] = bit(i);
    s.accel_check[i] = bit(3 + i);
  }
  s.ram = bit(6);
  s.eprom = bit(7);
  s.gyro_frequency = bit(8);
  s.gyro_rate = bit(9);
  s.gyro_quadrature = bit(10);
  s.gyro_pickoff = bit(11);
  s.accel = bit(12);
  s.accel_temperature = bit(13);
  s.bit_mode = (word >> 14) & 3;
  return s;
}

std::string Siimu02Status::toString() const {
  static const char* kModes[4] = {"startup/commanded-BIT-reporting", "startup-BIT-in-progress",
                                  "commanded-BIT-in-progress", "periodic-BIT-reporting"};
  char hex[8];
  std::snprintf(hex, sizeof hex, "0x%04X", raw);
  std::string flags;
  auto add = [&flags](bool on, const char* name) {
    if (!on) return;
    if (!flags.empty()) flags.push_back(',');
    flags.append(name);
  };
  const char* gyro[3] = {"gyro1", "gyro2", "gyro3"};
  const char* acc[3] = {"accel1", "accel2", "accel3"};
  for (int i = 0; i < 3; ++i) add(gyro_check[i], gyro[i]);
  for (int i = 0; i < 3; ++i) add(accel_check[i], acc[i]);
  add(ram, "ram");
  add(eprom, "eprom");
  add(gyro_frequency, "gyro-freq");
  add(gyro_rate, "gyro-rate");
  add(gyro_quadrature, "gyro-quad");
  add(gyro_pickoff, "gyro-pickoff");
  add(accel, "accel");
  add(accel_temperature, "accel-temp");
  std::string out(hex);
  out.append(" ").append(kModes[bit_mode]).append(", check bits set: ").append(flags.empty() ? "none" : flags);
  return out;
}

Siimu02StreamReader::Siimu02StreamReader(const Siimu02ReaderOptions& options)
    : options_(options), clock_(options.clock) {
  options_.validate();
}

void Siimu02StreamReader::push(const std::uint8_t* data, std::size_t n, TimeNs arrival_ns,
                               std::vector<ImuSample>& out, std::vector<wire::Siimu02Message>* raw) {
  scratch_.clear();
  decoder_.push(data, n, scratch_);
  for (const auto& msg : scratch_) {
    if (!have_count_) {
      sequence_ = msg.count;
      have_count_ = true;
    } else {
      // Unwrap the 16-bit count: the forward distance modulo 65536 (gaps are counted by the decoder).
      const std::uint16_t delta = static_cast<std::uint16_t>(msg.count - last_count_);
      sequence_ += delta;  // 0: a repeated count keeps its sequence
    }
    last_count_ = msg.count;
    if (msg.status != wire::kSiimu02StatusHealthy) ++status_not_healthy_;
    last_status_ = msg.status;
    TimeNs t_ns = options_.fit_host_clock ? clock_.stamp(sequence_, arrival_ns)
                                          : static_cast<TimeNs>(sequence_) * options_.clock.period_ns;
    // While the fit settles, a much less delayed message can lower the offset by more than a
    // period; keep the output strictly increasing (the estimator drops out-of-order samples).
    if (delivered_ > 0 && t_ns <= last_t_ns_) {
      t_ns = last_t_ns_ + 1;
      ++clamped_;  // counted: a reader starved at the start stamps its first samples late
    }
    last_t_ns_ = t_ns;
    out.push_back(wire::toImuSample(msg, t_ns, static_cast<std::uint32_t>(sequence_)));
    ++delivered_;
    if (raw) raw->push_back(msg);
  }
}

SourceCounters Siimu02StreamReader::counters() const {
  const auto& st = decoder_.stats();
  SourceCounters c;
  c.delivered = delivered_;
  c.corrupt = st.bad_checksum + st.non_finite;
  // The count says which messages are missing; those seen with a bad checksum are among them.
  c.dropped = st.missing_messages > st.bad_checksum ? st.missing_messages - st.bad_checksum : 0;
  c.garbage_bytes = st.garbage_bytes;
  std::ostringstream d;
  d << "count gaps " << st.count_gaps << ", bad checksum " << st.bad_checksum << ", non-finite values "
    << st.non_finite << ", stamps clamped to keep increasing " << clamped_
    << ", status not 0xC000: " << status_not_healthy_
    << ", last status " << decodeSiimu02Status(last_status_).toString();
  if (clock_.fitted()) d << ", host offset " << clock_.offsetNs() << " ns";
  c.detail = d.str();
  return c;
}

Siimu02SerialSource::Siimu02SerialSource(const std::string& path, const SerialOptions& serial,
                                         const Siimu02ReaderOptions& reader)
    : port_(path, serial), serial_(serial), reader_(reader) {}

std::string Siimu02SerialSource::describe() const {
  return "serial:" + port_.path() + " (SiIMU02, " + hil::describe(serial_) + ")";
}

ReadStatus Siimu02SerialSource::next(ImuSample& out, int timeout_ms) {
  const TimeNs deadline = monotonicNowNs() + static_cast<TimeNs>(timeout_ms) * 1'000'000;
  std::uint8_t buf[4096];
  while (queue_.empty()) {
    const TimeNs left_ns = deadline - monotonicNowNs();
    if (left_ns <= 0) {
      ++timeouts_;
      return ReadStatus::kTimeout;
    }
    const std::size_t n = port_.readSome(buf, sizeof buf, static_cast<int>((left_ns + 999'999) / 1'000'000));
    if (n == 0) continue;
    const TimeNs arrival_ns = monotonicNowNs();
    if (tap_) tap_(buf, n, arrival_ns);
    scratch_.clear();
    reader_.push(buf, n, arrival_ns, scratch_);
    queue_.insert(queue_.end(), scratch_.begin(), scratch_.end());
  }
  out = queue_.front();
  queue_.pop_front();
  return ReadStatus::kOk;
}

SourceCounters Siimu02SerialSource::counters() const {
  SourceCounters c = reader_.counters();
  c.timeouts = timeouts_;
  return c;
}

Siimu02FileSource::Siimu02FileSource(const std::string& path, const Siimu02ReaderOptions& reader)
    : path_(path), reader_([&] {
        Siimu02ReaderOptions r = reader;
        return r;
      }()) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("SiIMU02 raw file '" + path + "': cannot open");
  bytes_.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  if (std::filesystem::exists(path + ".idx")) chunks_ = readRawStreamIndex(path + ".idx", bytes_.size());
  if (chunks_.empty()) {
    // No host times: one chunk per 4 KiB, stamped from the count only.
    reader_ = Siimu02StreamReader([&] {
      Siimu02ReaderOptions r = reader;
      r.fit_host_clock = false;
      return r;
    }());
    for (std::size_t off = 0; off < bytes_.size(); off += 4096)
      chunks_.push_back({0, off, std::min<std::size_t>(4096, bytes_.size() - off)});
  }
}

std::string Siimu02FileSource::describe() const { return "file:" + path_ + " (SiIMU02 raw bytes)"; }

ReadStatus Siimu02FileSource::next(ImuSample& out, int /*timeout_ms*/) {
  while (queue_.empty()) {
    if (next_chunk_ >= chunks_.size()) return ReadStatus::kEnd;
    const RawChunk& c = chunks_[next_chunk_++];
    scratch_.clear();
    reader_.push(bytes_.data() + c.offset, c.length, c.arrival_ns, scratch_);
    queue_.insert(queue_.end(), scratch_.begin(), scratch_.end());
  }
  out = queue_.front();
  queue_.pop_front();
  return ReadStatus::kOk;
}

}  // namespace tamar::hil
