// GPS: emitter -> pty -> private gpsd -> our libgps client, and the real receiver logs replayed
// through the same path against the fixes gpsd's own regression files (.chk) hold.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "tamar/hil/emitters.hpp"
#include "tamar/hil/gps_sources.hpp"
#include "tamar/hil/serial_port.hpp"
#include "tamar/test/data.hpp"

namespace tamar::hil {
namespace {

// A receiver's line (gpsd starts hunting from the port's current settings).
const SerialOptions kNmeaLine{.baud = 9600, .stop_bits = 1, .low_latency = false};

struct SeenFix {
  std::int64_t utc_ns;  ///< compared as time of day: gpsd resolves RMC's 2-digit year against today
  double lat, lon;
};

std::vector<SeenFix> readFromGpsd(GpsdSource& client, int quiet_ms) {
  std::vector<SeenFix> seen;
  GpsFix f;
  while (client.next(f, quiet_ms) == ReadStatus::kOk) seen.push_back({client.lastUtcNs(), f.latitude_deg, f.longitude_deg});
  return seen;
}

bool sameTimeOfDay(std::int64_t a_ns, std::int64_t b_ns) {
  constexpr std::int64_t kDayNs = 86400LL * kNsPerSecond;
  return ((a_ns % kDayNs) + kDayNs) % kDayNs == ((b_ns % kDayNs) + kDayNs) % kDayNs;
}

/// gpsd re-hunts the line speed when its first watcher arrives, flushing the pty's input: repeat
/// `priming` (one real epoch) until a fix comes through, at most 50 times (5 s).
bool primeGpsd(int master_fd, GpsdSource& client, const std::vector<std::uint8_t>& priming) {
  GpsFix f;
  for (int i = 0; i < 50; ++i) {
    writeAllWithTimeout(master_fd, priming.data(), priming.size(), 1000);
    if (client.next(f, 100) == ReadStatus::kOk) {
      while (client.next(f, 200) == ReadStatus::kOk) {
      }
      return true;
    }
  }
  return false;
}

/// "2014-12-31T03:07:19.000Z" -> ns since 1970.
std::int64_t isoToUnixNs(const std::string& iso) {
  std::tm tm{};
  int ms = 0;
  if (std::sscanf(iso.c_str(), "%d-%d-%dT%d:%d:%d.%dZ", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour, &tm.tm_min,
                  &tm.tm_sec, &ms) < 6)
    return 0;
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return static_cast<std::int64_t>(timegm(&tm)) * kNsPerSecond + static_cast<std::int64_t>(ms) * 1'000'000;
}

TEST(HilGps, EmitterThroughPrivateGpsdDeliversTheEmittedFixes) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> jitter(-1e-3, 1e-3);
  std::vector<GpsFix> fixes;
  for (int i = 0; i < 8; ++i) {
    GpsFix f;
    f.t_ns = 10 * kNsPerSecond + i * 250'000'000LL;
    f.fix_valid = true;
    f.quality = GpsQuality::kGps;
    f.latitude_deg = 50.3625 + 1e-4 * i + jitter(rng);
    f.longitude_deg = -4.1460 + 2e-4 * i + jitter(rng);
    f.altitude_m = 52.0;
    f.speed_over_ground_mps = 3.0;
    f.course_over_ground_deg = 45.0;
    f.hdop = 0.9;
    f.satellites = 9;
    fixes.push_back(f);
  }
  PtyPair pty(kNmeaLine);
  GpsdProcess gpsd(pty.slavePath());
  GpsdSource client("127.0.0.1", gpsd.port(), GpsTimeMap{wire::kDefaultUtcNsAtT0});
  auto schedule = nmeaSchedule(fixes);
  ASSERT_TRUE(primeGpsd(pty.masterFd(), client, schedule.front().bytes));
  PacedWriter writer;
  writer.start(pty.masterFd(), std::move(schedule));
  const auto seen = readFromGpsd(client, 2000);
  writer.join();
  ASSERT_FALSE(seen.empty()) << client.counters().detail;
  for (const auto& f : fixes) {
    const std::int64_t utc = wire::kDefaultUtcNsAtT0 + f.t_ns;
    bool found = false;
    for (const auto& s : seen)
      if (sameTimeOfDay(s.utc_ns, utc) && std::abs(s.lat - f.latitude_deg) < 2e-7 &&
          std::abs(s.lon - f.longitude_deg) < 2e-7)
        found = true;
    EXPECT_TRUE(found) << "fix at t=" << f.t_ns << " lat " << f.latitude_deg << " not delivered; first seen "
                       << seen.front().utc_ns << " " << seen.front().lat << " " << seen.front().lon << "\n"
                       << std::string(nmeaSchedule({f}).front().bytes.begin(), nmeaSchedule({f}).front().bytes.end());
  }
  for (const auto& s : seen) EXPECT_GE(s.utc_ns, 0);
}

void replayLogMatchesChk(const std::filesystem::path& log, double min_fraction) {
  std::vector<SeenFix> expected;
  {
    std::ifstream chk(log.string() + ".chk");
    ASSERT_TRUE(chk) << log << ".chk";
    std::string line;
    while (std::getline(chk, line)) {
      if (line.empty() || line[0] != '{') continue;
      const auto j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_discarded() || j.value("class", "") != "TPV" || !j.contains("lat") || !j.contains("time")) continue;
      if (j.value("mode", 0) < 2) continue;
      const SeenFix f{isoToUnixNs(j["time"].get<std::string>()), j["lat"].get<double>(), j["lon"].get<double>()};
      if (expected.empty() || expected.back().utc_ns != f.utc_ns || expected.back().lat != f.lat) expected.push_back(f);
    }
  }
  ASSERT_GT(expected.size(), 3U);
  PtyPair pty(kNmeaLine);
  GpsdProcess gpsd(pty.slavePath());
  GpsdSource client("127.0.0.1", gpsd.port());
  auto schedule = nmeaLogSchedule(log.string(), 4'000'000);
  std::vector<std::uint8_t> first_epoch;  // the log's lines up to and including its first RMC
  for (const auto& c : schedule) {
    first_epoch.insert(first_epoch.end(), c.bytes.begin(), c.bytes.end());
    if (std::string(c.bytes.begin(), c.bytes.end()).find("RMC,") != std::string::npos) break;
  }
  ASSERT_TRUE(primeGpsd(pty.masterFd(), client, first_epoch));
  PacedWriter writer;
  writer.start(pty.masterFd(), std::move(schedule));
  const auto seen = readFromGpsd(client, 2500);
  writer.join();
  std::size_t found = 0;
  for (const auto& e : expected) {
    for (const auto& s : seen)
      if (sameTimeOfDay(s.utc_ns, e.utc_ns) && std::abs(s.lat - e.lat) < 1e-8 && std::abs(s.lon - e.lon) < 1e-8) {
        ++found;
        break;
      }
  }
  // Every fix we got must be one of gpsd's reference fixes (no invented or corrupted positions).
  std::size_t unknown = 0;
  for (const auto& s : seen) {
    if (s.utc_ns == 0) continue;  // undated: before the first RMC with a date
    bool ok = false;
    for (const auto& e : expected)
      if (sameTimeOfDay(s.utc_ns, e.utc_ns) && std::abs(s.lat - e.lat) < 1e-8 && std::abs(s.lon - e.lon) < 1e-8) ok = true;
    if (!ok) ++unknown;
  }
  std::printf("%s: %s; wrote %llu bytes, %llu unwritten\n", log.filename().c_str(), client.counters().detail.c_str(),
              static_cast<unsigned long long>(writer.bytesWritten()), static_cast<unsigned long long>(writer.bytesUnwritten()));
  std::printf("%s: %zu reference fixes, %zu found, %zu reports received, %zu not in the reference\n",
              log.filename().c_str(), expected.size(), found, seen.size(), unknown);
  EXPECT_GE(static_cast<double>(found), min_fraction * static_cast<double>(expected.size()));
  EXPECT_EQ(unknown, 0U);
}

TEST(HilGps, RealLogBu353s4ThroughGpsdGivesTheChkFixes) {
  TAMAR_REQUIRE_DATA(log, "nmea/bu353s4.log");
  replayLogMatchesChk(log, 0.9);
}

TEST(HilGps, RealLogNl2008uThroughGpsdGivesTheChkFixes) {
  TAMAR_REQUIRE_DATA(log, "nmea/nl2008u.log");
  replayLogMatchesChk(log, 0.9);
}

TEST(HilGps, NoGpsdIsAClearError) {
  const int port = freeLoopbackPort();
  try {
    GpsdSource client("127.0.0.1", std::to_string(port));
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(port)), std::string::npos);
  }
}

TEST(HilGps, NmeaFromAPtyWithGarbageIsCountedAndFixesArrive) {
  std::vector<GpsFix> fixes;
  for (int i = 0; i < 5; ++i) {
    GpsFix f;
    f.t_ns = i * 100'000'000LL;
    f.fix_valid = true;
    f.quality = GpsQuality::kGps;
    f.latitude_deg = 50.36 + 1e-4 * i;
    f.longitude_deg = -4.14;
    f.hdop = 1.0;
    f.satellites = 7;
    fixes.push_back(f);
  }
  auto chunks = nmeaSchedule(fixes);
  const std::string junk = "\x01\x02garbage$GPGGA,bad*00\r\n";
  chunks[2].bytes.insert(chunks[2].bytes.begin(), junk.begin(), junk.end());
  PtyPair pty;
  NmeaSerialSource src(pty.slavePath(), SerialOptions{.baud = 9600, .stop_bits = 1}, GpsTimeMap{wire::kDefaultUtcNsAtT0});
  PacedWriter writer;
  writer.start(pty.masterFd(), std::move(chunks));
  std::vector<GpsFix> got;
  GpsFix f;
  while (got.size() < fixes.size() && src.next(f, 2000) == ReadStatus::kOk) got.push_back(f);
  writer.join();
  ASSERT_EQ(got.size(), fixes.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].t_ns, fixes[i].t_ns);
    EXPECT_NEAR(got[i].latitude_deg, fixes[i].latitude_deg, 1e-6);
  }
  EXPECT_GE(src.counters().corrupt, 1U);
}

}  // namespace
}  // namespace tamar::hil
