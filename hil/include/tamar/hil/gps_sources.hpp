// GPS sources: a gpsd client (libgps, API 11), plain NMEA from a serial port or a file (for
// benches without gpsd), and a private gpsd process for tests and emitters.
//
// Time: NMEA and gpsd give UTC. A fix's t_ns is the receiver's measurement epoch mapped onto the
// Tamar clock; on the bench the map is the host's (CLOCK_REALTIME - CLOCK_MONOTONIC) at start, or
// an explicit UTC of Tamar time 0 for replay (see GpsTimeMap).
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "tamar/hil/serial_port.hpp"
#include "tamar/hil/sources.hpp"
#include "tamar/wire/nmea.hpp"

namespace tamar::hil {

/// UTC (ns since 1970) <-> Tamar clock.
struct GpsTimeMap {
  std::int64_t utc_ns_at_t0 = 0;  ///< UTC at Tamar time 0
  TimeNs toTamar(std::int64_t utc_ns) const { return utc_ns - utc_ns_at_t0; }
  /// The host's map: UTC now minus CLOCK_MONOTONIC now.
  static GpsTimeMap host();
};

/// `gpsd:HOST:PORT` — a gpsd client. Fixes with mode >= 2 and finite latitude/longitude are
/// delivered. With `deliver_no_fix`, a dated report without a fix (mode 1: the receiver lost the
/// sky) is delivered too, as a fix with fix_valid = false, so the estimator sees the outage begin
/// (as it does from `nmea:` sources). The rest are counted: no position, and undated reports
/// (gpsd's report of a stream's first GGA, before an RMC has given the date: it would carry no
/// epoch, so it is not delivered; a receiver must send RMC or ZDA for gpsd to date its fixes).
class GpsdSource : public GpsSource {
 public:
  /// Connects (throws std::runtime_error naming host:port and gpsd's reason on failure).
  GpsdSource(const std::string& host, const std::string& port, GpsTimeMap time_map = GpsTimeMap::host(),
             bool deliver_no_fix = false);
  ~GpsdSource() override;
  GpsdSource(const GpsdSource&) = delete;
  GpsdSource& operator=(const GpsdSource&) = delete;
  std::string describe() const override;
  ReadStatus next(GpsFix& out, int timeout_ms) override;
  SourceCounters counters() const override;
  /// UTC (ns since 1970) of the last delivered fix, as gpsd reported it.
  std::int64_t lastUtcNs() const { return last_utc_ns_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string host_, port_;
  GpsTimeMap map_;
  bool deliver_no_fix_ = false;
  std::uint64_t delivered_ = 0, rejected_ = 0, reports_ = 0, timeouts_ = 0, no_fix_ = 0, undated_ = 0;
  std::int64_t last_utc_ns_ = 0;
};

/// NMEA bytes in, fixes out (sim's parser and fix assembler); keeps every sentence's raw text.
class NmeaStreamReader {
 public:
  explicit NmeaStreamReader(GpsTimeMap map) : map_(map) {}
  void push(const std::uint8_t* data, std::size_t n, std::vector<GpsFix>& out);
  void finish(std::vector<GpsFix>& out);
  SourceCounters counters() const;

 private:
  void assemble(std::vector<GpsFix>& out);
  void deliver(std::vector<GpsFix>& out, std::size_t first);  ///< maps out[first..] onto the Tamar clock
  GpsTimeMap map_;
  wire::NmeaParser parser_;
  wire::NmeaFixAssembler assembler_;
  std::vector<wire::NmeaSentence> sentences_;
  std::uint64_t delivered_ = 0;
};

/// `nmea:/dev/ttyACM0` — NMEA straight from a receiver's serial port.
class NmeaSerialSource : public GpsSource {
 public:
  NmeaSerialSource(const std::string& path, const SerialOptions& serial, GpsTimeMap map = GpsTimeMap::host());
  std::string describe() const override;
  ReadStatus next(GpsFix& out, int timeout_ms) override;
  SourceCounters counters() const override;
  void setRawTap(std::function<void(const std::uint8_t*, std::size_t, TimeNs)> tap) { tap_ = std::move(tap); }

 private:
  SerialPort port_;
  SerialOptions serial_;
  NmeaStreamReader reader_;
  std::deque<GpsFix> queue_;
  std::vector<GpsFix> scratch_;
  std::function<void(const std::uint8_t*, std::size_t, TimeNs)> tap_;
  std::uint64_t timeouts_ = 0;
};

/// `file:PATH` — a raw NMEA text file (a receiver log, or our recording's nmea.txt).
class NmeaFileSource : public GpsSource {
 public:
  NmeaFileSource(const std::string& path, GpsTimeMap map);
  std::string describe() const override { return "file:" + path_ + " (NMEA)"; }
  ReadStatus next(GpsFix& out, int timeout_ms) override;
  SourceCounters counters() const override { return reader_.counters(); }

 private:
  std::string path_;
  std::deque<GpsFix> queue_;
  NmeaStreamReader reader_;
};

/// A private gpsd reading one device (a pty slave): `gpsd -N -n -b -S PORT -F SOCKET DEVICE`,
/// foreground, no root, own port on 127.0.0.1 (gpsd listens on loopback unless -G). Killed in the
/// destructor (SIGTERM, then SIGKILL after a bounded wait).
class GpsdProcess {
 public:
  /// Starts gpsd on a free loopback port and waits (at most `ready_timeout_ms`) until it accepts
  /// connections. Throws std::runtime_error when gpsd is missing or does not come up.
  explicit GpsdProcess(const std::string& device, int ready_timeout_ms = 5000,
                       const std::string& gpsd_path = "gpsd");
  ~GpsdProcess();
  GpsdProcess(const GpsdProcess&) = delete;
  GpsdProcess& operator=(const GpsdProcess&) = delete;
  const std::string& port() const { return port_; }
  pid_t pid() const { return pid_; }
  void stop();

 private:
  pid_t pid_ = -1;
  std::string port_;
  std::string dir_;
};

/// A free TCP port on 127.0.0.1 (bound then released; the kernel does not hand it out again at once).
int freeLoopbackPort();

}  // namespace tamar::hil
