#include "tamar/hil/gps_sources.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <gps.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace tamar::hil {

GpsTimeMap GpsTimeMap::host() { return GpsTimeMap{realtimeNowNs() - monotonicNowNs()}; }

// ---------------------------------------------------------------- gpsd client

struct GpsdSource::Impl {
  gps_data_t data{};
  bool open = false;
  GpsFix last{};
  bool have_last = false;
};

GpsdSource::GpsdSource(const std::string& host, const std::string& port, GpsTimeMap time_map, bool deliver_no_fix)
    : impl_(std::make_unique<Impl>()), host_(host), port_(port), map_(time_map), deliver_no_fix_(deliver_no_fix) {
  errno = 0;
  if (gps_open(host.c_str(), port.c_str(), &impl_->data) != 0)
    throw std::runtime_error("gpsd at " + host + ":" + port + ": gps_open failed: " + gps_errstr(errno));
  impl_->open = true;
  if (gps_stream(&impl_->data, WATCH_ENABLE | WATCH_JSON, nullptr) != 0) {
    gps_close(&impl_->data);
    impl_->open = false;
    throw std::runtime_error("gpsd at " + host + ":" + port + ": gps_stream(WATCH_ENABLE|WATCH_JSON) failed");
  }
}

GpsdSource::~GpsdSource() {
  if (impl_ && impl_->open) {
    (void)gps_stream(&impl_->data, WATCH_DISABLE, nullptr);
    gps_close(&impl_->data);
  }
}

std::string GpsdSource::describe() const { return "gpsd:" + host_ + ":" + port_ + " (libgps API " + std::to_string(GPSD_API_MAJOR_VERSION) + ")"; }

namespace {
GpsQuality qualityFromGpsd(int status, int mode) {
  if (mode < MODE_2D) return GpsQuality::kNoFix;
  switch (status) {
    case STATUS_DGPS_FIX: return GpsQuality::kDgps;
    case STATUS_RTK_FIX: return GpsQuality::kRtkFixed;
    case STATUS_RTK_FLT: return GpsQuality::kRtkFloat;
    case STATUS_DR: return GpsQuality::kEstimated;
    case STATUS_SIM: return GpsQuality::kSimulated;
    default: return GpsQuality::kGps;
  }
}
}  // namespace

ReadStatus GpsdSource::next(GpsFix& out, int timeout_ms) {
  const TimeNs deadline = monotonicNowNs() + static_cast<TimeNs>(timeout_ms) * 1'000'000;
  char message[4096];
  for (;;) {
    const TimeNs left_ns = deadline - monotonicNowNs();
    if (left_ns <= 0) {
      ++timeouts_;
      return ReadStatus::kTimeout;
    }
    if (!gps_waiting(&impl_->data, static_cast<int>(std::min<TimeNs>(left_ns / 1000, 1'000'000)))) continue;
    impl_->data.set = 0;
    message[0] = '\0';
    const int r = gps_read(&impl_->data, message, sizeof message);
    if (r < 0) throw std::runtime_error("gpsd at " + host_ + ":" + port_ + ": connection lost (gps_read " + std::to_string(r) + ")");
    if (r == 0) continue;
    ++reports_;
    if (std::strstr(message, "\"class\":\"TPV\"") == nullptr) continue;
    const gps_fix_t& fx = impl_->data.fix;
    if (deliver_no_fix_ && (impl_->data.set & MODE_SET) && fx.mode == MODE_NO_FIX && (impl_->data.set & TIME_SET) &&
        fx.time.tv_sec > 0) {
      // The receiver reports an epoch without a fix: pass it on as an invalid fix.
      GpsFix f;
      const std::int64_t utc_ns = static_cast<std::int64_t>(fx.time.tv_sec) * kNsPerSecond + fx.time.tv_nsec;
      f.t_ns = map_.toTamar(utc_ns);
      f.fix_valid = false;
      f.quality = GpsQuality::kNoFix;
      f.satellites = impl_->data.satellites_used;
      last_utc_ns_ = utc_ns;
      ++delivered_;
      ++no_fix_;
      out = f;
      return ReadStatus::kOk;
    }
    // The *_SET masks say what this report carried; positions are only valid from mode 2 on.
    if (!(impl_->data.set & LATLON_SET) || !(impl_->data.set & MODE_SET) || fx.mode < MODE_2D ||
        !std::isfinite(fx.latitude) || !std::isfinite(fx.longitude)) {
      ++rejected_;
      continue;
    }
    GpsFix f;
    const bool dated = (impl_->data.set & TIME_SET) && fx.time.tv_sec > 0;
    if (!dated) {
      // gpsd reports the first GGA of a stream before the RMC that dates it, then the same epoch
      // again with its date: stamped on arrival, the undated copy would come after its own epoch
      // and push the dated one out of order. Counted, not delivered.
      ++rejected_;
      ++undated_;
      continue;
    }
    const std::int64_t utc_ns = static_cast<std::int64_t>(fx.time.tv_sec) * kNsPerSecond + fx.time.tv_nsec;
    f.t_ns = map_.toTamar(utc_ns);
    f.fix_valid = true;
    f.quality = qualityFromGpsd(fx.status, fx.mode);
    f.latitude_deg = fx.latitude;
    f.longitude_deg = fx.longitude;
    f.altitude_m = std::isfinite(fx.altHAE) ? fx.altHAE : 0.0;
    f.speed_over_ground_mps = std::isfinite(fx.speed) && fx.speed >= 0 ? fx.speed : 0.0;
    f.course_over_ground_deg = std::isfinite(fx.track) ? std::fmod(fx.track + 360.0, 360.0) : 0.0;
    f.hdop = std::isfinite(impl_->data.dop.hdop) ? impl_->data.dop.hdop : 99.0;
    f.satellites = impl_->data.satellites_used;
    last_utc_ns_ = utc_ns;
    ++delivered_;
    out = f;
    return ReadStatus::kOk;
  }
}

SourceCounters GpsdSource::counters() const {
  SourceCounters c;
  c.delivered = delivered_;
  c.corrupt = 0;  // gpsd does not forward bad sentences
  c.timeouts = timeouts_;
  c.detail = "gpsd reports " + std::to_string(reports_) + ", TPV without a usable position " + std::to_string(rejected_);
  c.detail += " (undated " + std::to_string(undated_) + ")";
  if (deliver_no_fix_) c.detail += ", delivered as no-fix " + std::to_string(no_fix_);
  return c;
}

// ---------------------------------------------------------------- NMEA

void NmeaStreamReader::push(const std::uint8_t* data, std::size_t n, std::vector<GpsFix>& out) {
  sentences_.clear();
  parser_.feed(std::string_view(reinterpret_cast<const char*>(data), n), sentences_);
  assemble(out);
}

void NmeaStreamReader::finish(std::vector<GpsFix>& out) {
  sentences_.clear();
  parser_.finish(sentences_);
  assemble(out);
  const std::size_t first = out.size();
  assembler_.flush(out);
  deliver(out, first);
}

void NmeaStreamReader::assemble(std::vector<GpsFix>& out) {
  const std::size_t first = out.size();
  for (const auto& s : sentences_) assembler_.add(s, out);
  deliver(out, first);
}

void NmeaStreamReader::deliver(std::vector<GpsFix>& out, std::size_t first) {
  for (std::size_t i = first; i < out.size(); ++i) {
    out[i].t_ns = map_.toTamar(out[i].t_ns);
    ++delivered_;
  }
}

SourceCounters NmeaStreamReader::counters() const {
  const auto& st = parser_.stats();
  SourceCounters c;
  c.delivered = delivered_;
  c.corrupt = st.bad_checksum + st.malformed + st.too_long + st.out_of_range;
  c.garbage_bytes = st.garbage_bytes;
  const auto& ep = assembler_.stats();
  c.detail = "sentences " + std::to_string(st.sentences) + ", bad checksum " + std::to_string(st.bad_checksum) +
             ", malformed " + std::to_string(st.malformed) + ", too long " + std::to_string(st.too_long) +
             ", out of range " + std::to_string(st.out_of_range) + "; epochs " + std::to_string(ep.epochs) +
             " (GGA after RMC " + std::to_string(ep.merged_after_rmc) + ", without GGA " +
             std::to_string(ep.without_gga) + "), epochs without RMC " + std::to_string(ep.without_rmc);
  for (const auto& [why, n] : st.rejected_by_reason) c.detail += "; " + std::to_string(n) + "x " + why;
  return c;
}

NmeaSerialSource::NmeaSerialSource(const std::string& path, const SerialOptions& serial, GpsTimeMap map)
    : port_(path, serial), serial_(serial), reader_(map) {}

std::string NmeaSerialSource::describe() const { return "nmea:" + port_.path() + " (" + hil::describe(serial_) + ")"; }

ReadStatus NmeaSerialSource::next(GpsFix& out, int timeout_ms) {
  const TimeNs deadline = monotonicNowNs() + static_cast<TimeNs>(timeout_ms) * 1'000'000;
  std::uint8_t buf[2048];
  while (queue_.empty()) {
    const TimeNs left_ns = deadline - monotonicNowNs();
    if (left_ns <= 0) {
      ++timeouts_;
      return ReadStatus::kTimeout;
    }
    const std::size_t n = port_.readSome(buf, sizeof buf, static_cast<int>((left_ns + 999'999) / 1'000'000));
    if (n == 0) continue;
    if (tap_) tap_(buf, n, monotonicNowNs());
    scratch_.clear();
    reader_.push(buf, n, scratch_);
    queue_.insert(queue_.end(), scratch_.begin(), scratch_.end());
  }
  out = queue_.front();
  queue_.pop_front();
  return ReadStatus::kOk;
}

SourceCounters NmeaSerialSource::counters() const {
  SourceCounters c = reader_.counters();
  c.timeouts = timeouts_;
  return c;
}

NmeaFileSource::NmeaFileSource(const std::string& path, GpsTimeMap map) : path_(path), reader_(map) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("NMEA file '" + path + "': cannot open");
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::vector<GpsFix> fixes;
  reader_.push(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), fixes);
  reader_.finish(fixes);
  queue_.assign(fixes.begin(), fixes.end());
}

ReadStatus NmeaFileSource::next(GpsFix& out, int /*timeout_ms*/) {
  if (queue_.empty()) return ReadStatus::kEnd;
  out = queue_.front();
  queue_.pop_front();
  return ReadStatus::kOk;
}

// ---------------------------------------------------------------- private gpsd

int freeLoopbackPort() {
  const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (s < 0) throw std::runtime_error(std::string("freeLoopbackPort: socket: ") + std::strerror(errno));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(s);
    throw std::runtime_error(std::string("freeLoopbackPort: bind: ") + std::strerror(errno));
  }
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(s);
  return ntohs(a.sin_port);
}

namespace {
bool loopbackAccepts(int port) {
  const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (s < 0) return false;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool ok = ::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  ::close(s);
  return ok;
}
}  // namespace

GpsdProcess::GpsdProcess(const std::string& device, int ready_timeout_ms, const std::string& gpsd_path) {
  char tmpl[] = "/tmp/tamar-gpsd-XXXXXX";
  if (!mkdtemp(tmpl)) throw std::runtime_error(std::string("GpsdProcess: mkdtemp: ") + std::strerror(errno));
  dir_ = tmpl;
  const int port = freeLoopbackPort();
  port_ = std::to_string(port);
  const std::string socket_path = dir_ + "/gpsd.sock";
  // TAMAR_GPSD_LOG=FILE keeps a debug log of the private gpsd (-D 3) for diagnosis.
  const char* debug_log = std::getenv("TAMAR_GPSD_LOG");
  const std::string log_path = debug_log ? std::string(debug_log) : dir_ + "/gpsd.log";
  std::string exe = gpsd_path;
  if (exe.find('/') == std::string::npos) {
    for (const char* d : {"/usr/sbin/", "/usr/bin/", "/sbin/", "/usr/local/sbin/"})
      if (::access((std::string(d) + gpsd_path).c_str(), X_OK) == 0) {
        exe = std::string(d) + gpsd_path;
        break;
      }
  }
  if (::access(exe.c_str(), X_OK) != 0) throw std::runtime_error("GpsdProcess: gpsd not found ('" + gpsd_path + "'; Debian package gpsd)");
  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error(std::string("GpsdProcess: fork: ") + std::strerror(errno));
  if (pid_ == 0) {
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    // -N foreground, -n no wait for a client, -b read-only (never reconfigure the device),
    // -S own port (loopback only: no -G), -F own control socket.
    if (debug_log)
      ::execl(exe.c_str(), exe.c_str(), "-N", "-n", "-b", "-D", "3", "-S", port_.c_str(), "-F", socket_path.c_str(),
              device.c_str(), static_cast<char*>(nullptr));
    else
      ::execl(exe.c_str(), exe.c_str(), "-N", "-n", "-b", "-S", port_.c_str(), "-F", socket_path.c_str(),
              device.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const TimeNs deadline = monotonicNowNs() + static_cast<TimeNs>(ready_timeout_ms) * 1'000'000;
  while (!loopbackAccepts(port)) {
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      std::ifstream lf(log_path);
      const std::string log((std::istreambuf_iterator<char>(lf)), std::istreambuf_iterator<char>());
      throw std::runtime_error("GpsdProcess: gpsd exited at start: " + log);
    }
    if (monotonicNowNs() > deadline) {
      stop();
      throw std::runtime_error("GpsdProcess: gpsd did not accept connections on 127.0.0.1:" + port_ + " within " +
                               std::to_string(ready_timeout_ms) + " ms");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

void GpsdProcess::stop() {
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    const TimeNs deadline = monotonicNowNs() + 2 * kNsPerSecond;
    int status = 0;
    while (::waitpid(pid_, &status, WNOHANG) == 0) {
      if (monotonicNowNs() > deadline) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    pid_ = -1;
  }
  if (!dir_.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
    dir_.clear();
  }
}

GpsdProcess::~GpsdProcess() { stop(); }

}  // namespace tamar::hil
