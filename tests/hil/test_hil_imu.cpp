// SiIMU02 driver: emitter -> pty -> driver round trips, fault recovery, the host-clock fit.
#include <gtest/gtest.h>

#include <random>

#include "tamar/hil/emitters.hpp"
#include "tamar/hil/serial_port.hpp"
#include "tamar/hil/siimu02_driver.hpp"

namespace tamar::hil {
namespace {

std::vector<wire::Siimu02Message> seededMessages(std::size_t n, std::uint16_t first_count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.0F, 1.0F);
  std::vector<wire::Siimu02Message> out;
  for (std::size_t i = 0; i < n; ++i) {
    wire::Siimu02Message m;
    m.count = static_cast<std::uint16_t>(first_count + i);
    for (int a = 0; a < 3; ++a) {
      m.rate_dps[a] = 5.0F * noise(rng);
      m.quadrature_dps[a] = 0.01F * noise(rng);
      m.resonator_hz[a] = 14000.0F + noise(rng);
      m.accel_g[a] = (a == 0 ? 1.0F : 0.0F) + 0.01F * noise(rng);
      m.temperature_c[a] = 25.0F + noise(rng);
    }
    m.status = (i % 97 == 5) ? 0x4001 : wire::kSiimu02StatusHealthy;
    out.push_back(m);
  }
  return out;
}

/// Reads everything the source delivers until it stays silent for `quiet_ms`.
std::vector<ImuSample> drain(ImuSource& src, std::size_t expected, int quiet_ms = 1500) {
  std::vector<ImuSample> got;
  ImuSample s;
  while (got.size() < expected && src.next(s, quiet_ms) == ReadStatus::kOk) got.push_back(s);
  // Anything extra would be a bug: give it a short chance to show up.
  while (src.next(s, 100) == ReadStatus::kOk) got.push_back(s);
  return got;
}

TEST(HilSerial, PtyAcceptsSiimuLineSettingsAndTimesOutWhenSilent) {
  PtyPair pty;
  SerialOptions o;
  o.rtscts = true;
  SerialPort port(pty.slavePath(), o);
  std::uint8_t buf[16];
  const TimeNs t0 = monotonicNowNs();
  EXPECT_EQ(port.readSome(buf, sizeof buf, 50), 0U);
  EXPECT_GE(monotonicNowNs() - t0, 40'000'000);  // it did wait, and returned
  const std::uint8_t hello[3] = {1, 2, 3};
  ASSERT_EQ(writeAllWithTimeout(pty.masterFd(), hello, 3, 1000), 3U);
  std::size_t n = 0;
  for (int i = 0; i < 20 && n < 3; ++i) n += port.readSome(buf + n, sizeof buf - n, 100);
  ASSERT_EQ(n, 3U);
  EXPECT_EQ(buf[2], 3);
}

TEST(HilSerial, OpeningAMissingPortNamesIt) {
  try {
    SerialPort p("/dev/does-not-exist-tamar", SerialOptions{});
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/does-not-exist-tamar"), std::string::npos);
  }
  SerialOptions bad;
  bad.baud = 12345;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(HilImu, EmitterToPtyToDriverDecodesEveryMessageExactly) {
  const auto msgs = seededMessages(250, 65400, 7);  // crosses the 16-bit count wrap
  PtyPair pty;
  Siimu02SerialSource src(pty.slavePath());
  Siimu02EmitLog log;
  PacedWriter writer;
  writer.start(pty.masterFd(), siimu02Schedule(msgs, 4'000'000, {}, &log));  // 250 Hz, 1 s
  const auto got = drain(src, msgs.size());
  writer.join();
  ASSERT_EQ(got.size(), msgs.size());
  for (std::size_t i = 0; i < msgs.size(); ++i) {
    const ImuSample expected = wire::toImuSample(msgs[i], 0, 0);
    EXPECT_EQ(got[i].gyro_radps, expected.gyro_radps) << i;  // bit-exact through the wire
    EXPECT_EQ(got[i].accel_mps2, expected.accel_mps2) << i;
    EXPECT_EQ(got[i].sequence, 65400U + i) << i;  // unwrapped across 65535 -> 0
    if (i > 0) {
      EXPECT_GT(got[i].t_ns, got[i - 1].t_ns);
    }
  }
  const auto c = src.counters();
  EXPECT_EQ(c.delivered, msgs.size());
  EXPECT_EQ(c.corrupt, 0U);
  EXPECT_EQ(c.dropped, 0U);
  EXPECT_EQ(c.garbage_bytes, 0U);
  EXPECT_EQ(src.reader().statusNotHealthy(), 3U);  // i = 5, 102, 199
  // Stamps come from the count, not the arrival: a step is never longer than one period plus the
  // allowed drift leak of the fitted offset (200 ppm of 4 ms = 800 ns), however late a read was
  // (it is shorter only when a less-delayed message lowers the running minimum).
  for (std::size_t i = 1; i < got.size(); ++i) EXPECT_LE(got[i].t_ns - got[i - 1].t_ns, 4'000'800) << i;
}

TEST(HilImu, GarbageSplitWritesAndBadChecksumsAreCountedAndEveryGoodMessageArrives) {
  const auto msgs = seededMessages(600, 100, 11);
  Siimu02FaultOptions faults;
  faults.garbage_probability = 0.1;
  faults.corrupt_probability = 0.05;
  faults.drop_probability = 0.03;
  faults.split_probability = 0.3;
  faults.seed = 42;
  Siimu02EmitLog log;
  auto chunks = siimu02Schedule(msgs, 1'000'000, faults, &log);  // 1 kHz: 0.6 s
  ASSERT_GT(log.corrupted, 10U);
  ASSERT_GT(log.dropped, 5U);
  ASSERT_GT(log.garbage_bytes, 100U);
  PtyPair pty;
  Siimu02SerialSource src(pty.slavePath());
  PacedWriter writer;
  writer.start(pty.masterFd(), std::move(chunks));
  const auto got = drain(src, log.good.size());
  writer.join();
  ASSERT_EQ(got.size(), log.good.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].gyro_radps, wire::toImuSample(log.good[i], 0).gyro_radps) << i;
    EXPECT_EQ(got[i].sequence, log.good[i].count) << i;
  }
  const auto c = src.counters();
  EXPECT_EQ(c.delivered, log.good.size());
  EXPECT_EQ(c.corrupt, log.corrupted);
  EXPECT_EQ(c.dropped, log.dropped);
  EXPECT_EQ(c.delivered + c.corrupt + c.dropped, msgs.size());
  EXPECT_GE(c.garbage_bytes, log.garbage_bytes);  // plus the bytes of the corrupt messages
}

TEST(HilImu, OneByteAtATimeInTheReaderGivesTheSameResult) {
  const auto msgs = seededMessages(50, 0, 3);
  auto chunks = siimu02Schedule(msgs, 0, {});
  Siimu02StreamReader reader;
  std::vector<ImuSample> out;
  TimeNs t = 0;
  for (const auto& c : chunks)
    for (std::uint8_t b : c.bytes) reader.push(&b, 1, t += 1000, out);
  ASSERT_EQ(out.size(), msgs.size());
  EXPECT_EQ(reader.counters().garbage_bytes, 0U);
}

TEST(HilImuClock, RunningMinimumRecoversTheOffsetUnderJitter) {
  std::mt19937_64 rng(5);
  std::exponential_distribution<double> latency_ms(1.0 / 3.0);  // mean 3 ms, always >= 0
  CountClockOptions o;
  o.max_drift_ppm = 0.0;
  CountClock clock(o);
  const TimeNs true_offset = 123'456'789;
  TimeNs last_err = 0;
  for (std::uint64_t seq = 1000; seq < 3000; ++seq) {
    const TimeNs true_t = static_cast<TimeNs>(seq) * 4'000'000 + true_offset;
    const TimeNs arrival = true_t + static_cast<TimeNs>(latency_ms(rng) * 1e6);
    const TimeNs stamped = clock.stamp(seq, arrival);
    EXPECT_GE(stamped, true_t);  // the minimum never undershoots
    last_err = stamped - true_t;
  }
  EXPECT_LT(last_err, 50'000);  // 2000 samples: the least latency is well under 50 us
  CountClockOptions bad;
  bad.period_ns = 0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(HilImuStatus, StatusWordDecodes) {
  const auto s = decodeSiimu02Status(0xC000);
  EXPECT_EQ(s.bit_mode, 3);
  EXPECT_FALSE(s.gyro_check[0]);
  const auto t = decodeSiimu02Status(0x4000 | (1U << 2) | (1U << 13));
  EXPECT_EQ(t.bit_mode, 1);
  EXPECT_TRUE(t.gyro_check[2]);
  EXPECT_TRUE(t.accel_temperature);
  EXPECT_NE(t.toString().find("accel-temp"), std::string::npos);
}

}  // namespace
}  // namespace tamar::hil
