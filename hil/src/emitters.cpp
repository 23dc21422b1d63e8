#include "tamar/hil/emitters.hpp"

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <ctime>
#include <fstream>
#include <memory>
#include <random>
#include <stdexcept>

#include "tamar/hil/serial_port.hpp"
#include "tamar/hil/sources.hpp"

namespace tamar::hil {

PacedWriter::~PacedWriter() {
  stop();
  join();
}

void PacedWriter::start(int fd, std::vector<PacedChunk> chunks, TimeNs start_ns) {
  auto all = std::make_shared<std::vector<PacedChunk>>(std::move(chunks));
  start(
      fd,
      [all, i = std::size_t{0}](PacedChunk& out) mutable {
        if (i >= all->size()) return false;
        out = std::move((*all)[i++]);
        return true;
      },
      start_ns);
}

void PacedWriter::start(int fd, ChunkSource next, TimeNs start_ns) {
  if (thread_.joinable()) throw std::logic_error("PacedWriter::start: already running");
  if (!next) throw std::invalid_argument("PacedWriter::start: no chunk source");
  stop_ = false;
  finished_ = false;
  error_.clear();
  if (start_ns == 0) start_ns = monotonicNowNs();
  thread_ = std::thread([this, fd, next = std::move(next), start_ns]() mutable {
    bool stalled = false;  // the reader stopped: try each chunk once instead of waiting 1 s for it
    PacedChunk c;
    try {
      while (!stop_.load() && next(c)) {
        const TimeNs due = start_ns + c.due_ns;
        timespec ts{static_cast<time_t>(due / kNsPerSecond), static_cast<long>(due % kNsPerSecond)};
        // Absolute deadlines: sleeping late once does not shift every later message.
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
        }
        const TimeNs late_ns = monotonicNowNs() - due;
        if (late_ns > 2'000'000) ++late_;
        if (late_ns > max_late_ns_.load()) max_late_ns_ = late_ns;
        std::size_t w = 0;
        try {
          w = writeAllWithTimeout(fd, c.bytes.data(), c.bytes.size(), stalled ? 0 : 1000);
        } catch (const std::exception&) {
          w = 0;
        }
        stalled = w < c.bytes.size();
        ++chunks_;
        if (stalled) ++chunks_unwritten_;
        bytes_written_ += w;
        unwritten_ += c.bytes.size() - w;
      }
    } catch (const std::exception& e) {
      error_ = e.what();
    }
    finished_ = true;
  });
}

std::string PacedWriter::error() const { return finished_.load() ? error_ : std::string(); }

void PacedWriter::join() {
  if (thread_.joinable()) thread_.join();
}

void PacedWriter::stop() { stop_ = true; }

void Siimu02FaultOptions::validate() const {
  auto prob = [](double p, const char* name) {
    if (!(p >= 0.0 && p <= 1.0)) throw std::invalid_argument(std::string("Siimu02FaultOptions.") + name + ": must be in [0, 1]");
  };
  prob(garbage_probability, "garbage_probability");
  prob(corrupt_probability, "corrupt_probability");
  prob(drop_probability, "drop_probability");
  prob(split_probability, "split_probability");
  if (max_garbage_bytes < 1 || max_garbage_bytes > 4096)
    throw std::invalid_argument("Siimu02FaultOptions.max_garbage_bytes: must be in [1, 4096]");
}

std::vector<PacedChunk> siimu02Schedule(const std::vector<wire::Siimu02Message>& messages, TimeNs period_ns,
                                        const Siimu02FaultOptions& faults, Siimu02EmitLog* log) {
  faults.validate();
  if (period_ns < 0) throw std::invalid_argument("siimu02Schedule: period_ns must be >= 0");
  std::mt19937_64 rng(faults.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<PacedChunk> out;
  out.reserve(messages.size() + 16);
  for (std::size_t i = 0; i < messages.size(); ++i) {
    const TimeNs due = static_cast<TimeNs>(i) * period_ns;
    std::vector<std::uint8_t> bytes;
    if (u(rng) < faults.garbage_probability) {
      const int n = 1 + static_cast<int>(rng() % static_cast<std::uint64_t>(faults.max_garbage_bytes));
      for (int k = 0; k < n; ++k) {
        std::uint8_t b = static_cast<std::uint8_t>(rng());
        if (b == wire::kSiimu02Header0) b = 0x00;  // never a fake header
        bytes.push_back(b);
      }
      if (log) log->garbage_bytes += static_cast<std::uint64_t>(n);
    }
    if (u(rng) < faults.drop_probability) {
      if (log) ++log->dropped;
      if (!bytes.empty()) out.push_back({due, std::move(bytes)});
      continue;
    }
    auto msg = wire::encodeSiimu02(messages[i]);
    if (u(rng) < faults.corrupt_probability) {
      // A payload byte (4..63): never the header, so the decoder sees a candidate and rejects it.
      const std::size_t at = 4 + static_cast<std::size_t>(rng() % 60);
      msg[at] ^= static_cast<std::uint8_t>(1U << (rng() % 8));
      if (log) ++log->corrupted;
    } else if (log) {
      log->good.push_back(messages[i]);
    }
    if (u(rng) < faults.split_probability) {
      const std::size_t cut = 1 + static_cast<std::size_t>(rng() % (msg.size() - 1));
      bytes.insert(bytes.end(), msg.begin(), msg.begin() + static_cast<std::ptrdiff_t>(cut));
      out.push_back({due, std::move(bytes)});
      // The rest a little later, as a UART FIFO would deliver it.
      out.push_back({due + period_ns / 4, std::vector<std::uint8_t>(msg.begin() + static_cast<std::ptrdiff_t>(cut), msg.end())});
      continue;
    }
    bytes.insert(bytes.end(), msg.begin(), msg.end());
    out.push_back({due, std::move(bytes)});
  }
  return out;
}

std::vector<wire::Siimu02Message> siimu02Messages(const std::vector<ImuSample>& samples, std::uint16_t first_count) {
  std::vector<wire::Siimu02Message> out;
  out.reserve(samples.size());
  std::uint16_t count = first_count;
  for (const auto& s : samples) out.push_back(wire::fromImuSample(s, count++));
  return out;
}

std::vector<PacedChunk> nmeaSchedule(const std::vector<GpsFix>& fixes, const wire::NmeaEncodeOptions& options) {
  std::vector<PacedChunk> out;
  if (fixes.empty()) return out;
  const TimeNs t0 = fixes.front().t_ns;
  for (const auto& f : fixes) {
    const std::string s = wire::encodeGga(f, options) + wire::encodeRmc(f, options) + wire::encodeVtg(f, options);
    out.push_back({f.t_ns - t0, std::vector<std::uint8_t>(s.begin(), s.end())});
  }
  return out;
}

std::vector<PacedChunk> nmeaLogSchedule(const std::string& path, TimeNs period_ns) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("NMEA log '" + path + "': cannot open");
  std::vector<PacedChunk> out;
  std::string line;
  TimeNs due = 0;
  while (std::getline(f, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    line += "\r\n";
    out.push_back({due, std::vector<std::uint8_t>(line.begin(), line.end())});
    due += period_ns;
  }
  return out;
}

PacedChunk siimu02TimedChunk(TimeNs due_ns, const wire::Siimu02Message& message) {
  const auto bytes = wire::encodeSiimu02(message);
  return {due_ns, std::vector<std::uint8_t>(bytes.begin(), bytes.end())};
}

PacedChunk nmeaTimedChunk(TimeNs due_ns, const GpsFix& fix, const wire::NmeaEncodeOptions& options) {
  const std::string s = wire::encodeGga(fix, options) + wire::encodeRmc(fix, options) + wire::encodeVtg(fix, options);
  return {due_ns, std::vector<std::uint8_t>(s.begin(), s.end())};
}

std::vector<PacedChunk> siimu02TimedSchedule(const std::vector<std::pair<TimeNs, wire::Siimu02Message>>& messages) {
  std::vector<PacedChunk> out;
  out.reserve(messages.size());
  for (const auto& [due, msg] : messages) out.push_back(siimu02TimedChunk(due, msg));
  return out;
}

std::vector<PacedChunk> nmeaTimedSchedule(const std::vector<std::pair<TimeNs, GpsFix>>& fixes,
                                          const wire::NmeaEncodeOptions& options) {
  options.validate();
  std::vector<PacedChunk> out;
  out.reserve(fixes.size());
  for (const auto& [due, f] : fixes) out.push_back(nmeaTimedChunk(due, f, options));
  return out;
}

TimeNs wholeSecondStart(TimeNs delay_ns, std::int64_t* utc_ns_at_start) {
  if (delay_ns < 0) throw std::invalid_argument("wholeSecondStart: delay_ns must be >= 0");
  // Read both clocks close together (the pair with the shortest gap of a few tries).
  TimeNs best_gap = INT64_MAX, mono = 0, real = 0;
  for (int i = 0; i < 5; ++i) {
    const TimeNs m0 = monotonicNowNs(), r = realtimeNowNs(), m1 = monotonicNowNs();
    if (m1 - m0 < best_gap) {
      best_gap = m1 - m0;
      mono = m0 + (m1 - m0) / 2;
      real = r;
    }
  }
  const TimeNs real_start = ((real + delay_ns) / kNsPerSecond + 1) * kNsPerSecond;
  if (utc_ns_at_start) *utc_ns_at_start = real_start;
  return mono + (real_start - real);
}

}  // namespace tamar::hil
