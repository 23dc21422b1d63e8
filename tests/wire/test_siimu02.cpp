// SiIMU02 codec: the shared test vector byte for byte, round trips, the decoder under garbage,
// truncation, bit flips and split reads, and the axis map (det -1, gravity, rotation sense).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "tamar/wire/siimu02.hpp"

namespace tamar::wire {
namespace {

std::vector<std::uint8_t> fromHex(const std::string& hex) {
  std::vector<std::uint8_t> out;
  std::string digits;
  for (char c : hex)
    if (std::isxdigit(static_cast<unsigned char>(c))) digits.push_back(c);
  for (std::size_t i = 0; i + 1 < digits.size(); i += 2)
    out.push_back(static_cast<std::uint8_t>(std::stoi(digits.substr(i, 2), nullptr, 16)));
  return out;
}

Siimu02Message vectorMessage() {
  Siimu02Message m;
  m.count = 1;
  m.accel_g = {1.0F, 0.0F, 0.0F};
  m.temperature_c = {25.0F, 25.0F, 25.0F};
  m.status = 0xC000;
  return m;
}

Siimu02Message randomMessage(std::mt19937_64& rng, std::uint16_t count) {
  std::uniform_real_distribution<float> u(-100.0F, 100.0F);
  Siimu02Message m;
  m.count = count;
  for (int i = 0; i < 3; ++i) {
    m.rate_dps[i] = u(rng);
    m.quadrature_dps[i] = u(rng) * 0.01F;
    m.resonator_hz[i] = 14000.0F + u(rng);
    m.accel_g[i] = u(rng) * 0.02F;
    m.temperature_c[i] = 25.0F + u(rng) * 0.1F;
  }
  m.status = static_cast<std::uint16_t>(0xC000 | (rng() & 0x3F));
  return m;
}

TEST(Siimu02Encoder, ReproducesSharedTestVectorByteForByte) {
  // ../shared/notes/siimu02.md
  const auto expected = fromHex(
      "55aa 0001 00000000 00000000 00000000 3f800000 41c80000"
      "          00000000 00000000 00000000 00000000 41c80000"
      "          00000000 00000000 00000000 00000000 41c80000 c000 e57d");
  ASSERT_EQ(expected.size(), kSiimu02MessageBytes);
  const auto bytes = encodeSiimu02(vectorMessage());
  EXPECT_EQ(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), expected);
}

TEST(Siimu02Encoder, AllWordsSumToZero) {
  std::mt19937_64 rng(11);
  for (int k = 0; k < 100; ++k) {
    const auto b = encodeSiimu02(randomMessage(rng, static_cast<std::uint16_t>(k)));
    std::uint32_t sum = 0;
    for (std::size_t i = 0; i < b.size(); i += 2) sum += (static_cast<unsigned>(b[i]) << 8) | b[i + 1];
    EXPECT_EQ(sum & 0xFFFFU, 0U);
  }
}

TEST(Siimu02Decoder, RoundTripsRandomMessagesExactly) {
  std::mt19937_64 rng(12);
  Siimu02Decoder dec;
  std::vector<Siimu02Message> sent, got;
  for (int k = 0; k < 500; ++k) {
    sent.push_back(randomMessage(rng, static_cast<std::uint16_t>(65500 + k)));  // wraps at 65536
    const auto b = encodeSiimu02(sent.back());
    dec.push(b.data(), b.size(), got);
  }
  ASSERT_EQ(got.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) EXPECT_EQ(got[i], sent[i]) << i;
  EXPECT_EQ(dec.stats().good, 500U);
  EXPECT_EQ(dec.stats().bad_checksum, 0U);
  EXPECT_EQ(dec.stats().garbage_bytes, 0U);
  EXPECT_EQ(dec.stats().count_gaps, 0U);
  EXPECT_EQ(dec.lastSequence(), 65500U + 499U);
}

TEST(Siimu02Decoder, SplitReadsOfAnySizeGiveTheSameMessages) {
  std::mt19937_64 rng(13);
  std::vector<std::uint8_t> stream;
  std::vector<Siimu02Message> sent;
  for (int k = 0; k < 200; ++k) {
    sent.push_back(randomMessage(rng, static_cast<std::uint16_t>(k)));
    const auto b = encodeSiimu02(sent.back());
    stream.insert(stream.end(), b.begin(), b.end());
  }
  for (std::size_t chunk : {std::size_t{1}, std::size_t{2}, std::size_t{7}, std::size_t{67}, std::size_t{69}}) {
    Siimu02Decoder dec;
    std::vector<Siimu02Message> got;
    for (std::size_t i = 0; i < stream.size(); i += chunk)
      dec.push(stream.data() + i, std::min(chunk, stream.size() - i), got);
    ASSERT_EQ(got.size(), sent.size()) << "chunk " << chunk;
    EXPECT_EQ(got, sent);
    EXPECT_EQ(dec.pendingBytes(), 0U);
  }
  // Random chunk sizes.
  Siimu02Decoder dec;
  std::vector<Siimu02Message> got;
  std::uniform_int_distribution<std::size_t> len(0, 150);
  for (std::size_t i = 0; i < stream.size();) {
    const std::size_t n = std::min(len(rng), stream.size() - i);
    dec.push(stream.data() + i, n, got);
    i += n;
  }
  EXPECT_EQ(got, sent);
}

TEST(Siimu02Decoder, ResyncsAfterGarbageAndCountsIt) {
  std::mt19937_64 rng(14);
  Siimu02Decoder dec;
  std::vector<Siimu02Message> got;
  std::uint64_t garbage = 0;
  for (int k = 0; k < 300; ++k) {
    // Garbage without the header pattern so the expected count is exact.
    const std::size_t n = rng() % 40;
    std::vector<std::uint8_t> junk(n);
    for (auto& b : junk) {
      b = static_cast<std::uint8_t>(rng());
      if (b == 0x55) b = 0x56;
    }
    garbage += n;
    dec.push(junk.data(), junk.size(), got);
    const auto b = encodeSiimu02(randomMessage(rng, static_cast<std::uint16_t>(k)));
    dec.push(b.data(), b.size(), got);
  }
  EXPECT_EQ(got.size(), 300U);
  EXPECT_EQ(dec.stats().good, 300U);
  EXPECT_EQ(dec.stats().garbage_bytes, garbage);
  EXPECT_EQ(dec.stats().count_gaps, 0U);
}

TEST(Siimu02Decoder, BitFlipsAndTruncationAreReportedNeverAccepted) {
  std::mt19937_64 rng(15);
  Siimu02Decoder dec;
  std::vector<Siimu02Message> got;
  std::vector<std::uint16_t> intact_counts;
  int corrupted = 0;
  // Losses before the first good message cannot be known, so the stream starts intact.
  const auto first = encodeSiimu02(randomMessage(rng, 0));
  intact_counts.push_back(0);
  dec.push(first.data(), first.size(), got);
  for (int k = 1; k < 1000; ++k) {
    auto msg = randomMessage(rng, static_cast<std::uint16_t>(k));
    auto b = encodeSiimu02(msg);
    const int what = static_cast<int>(rng() % 4);
    if (what == 1) {  // one bit flipped anywhere after the header
      const std::size_t byte = 2 + rng() % (kSiimu02MessageBytes - 2);
      b[byte] ^= static_cast<std::uint8_t>(1U << (rng() % 8));
      ++corrupted;
      dec.push(b.data(), b.size(), got);
    } else if (what == 2) {  // truncated: only the first part arrives
      const std::size_t n = 2 + rng() % (kSiimu02MessageBytes - 3);
      ++corrupted;
      dec.push(b.data(), n, got);
    } else {
      intact_counts.push_back(msg.count);
      dec.push(b.data(), b.size(), got);
    }
  }
  const auto last = encodeSiimu02(randomMessage(rng, 1000));  // an intact message ends the stream
  intact_counts.push_back(1000);
  dec.push(last.data(), last.size(), got);
  // Every intact message is decoded, no corrupted one ever is.
  ASSERT_EQ(got.size(), intact_counts.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].count, intact_counts[i]);
  // Every lost message shows in the count continuity.
  EXPECT_EQ(dec.stats().missing_messages, static_cast<std::uint64_t>(corrupted));
  EXPECT_GT(dec.stats().bad_checksum, 0U);
  EXPECT_GT(dec.stats().count_gaps, 0U);
}

TEST(Siimu02Decoder, RandomBytesNeverCrashAndBufferStaysBounded) {
  std::mt19937_64 rng(16);
  Siimu02Decoder dec;
  std::vector<Siimu02Message> got;
  for (int k = 0; k < 2000; ++k) {
    std::vector<std::uint8_t> junk(rng() % 200);
    for (auto& b : junk) b = static_cast<std::uint8_t>(rng() % 3 == 0 ? (rng() % 2 ? 0x55 : 0xAA) : rng());
    dec.push(junk.data(), junk.size(), got);
    ASSERT_LT(dec.pendingBytes(), kSiimu02MessageBytes);
  }
  EXPECT_GT(dec.stats().garbage_bytes, 0U);
}

TEST(Siimu02AxisMap, IsAReflection) {
  const Eigen::Matrix3d M = siimu02AxisMap();
  EXPECT_NEAR(M.determinant(), -1.0, 1e-15);
  EXPECT_TRUE((M.transpose() * M).isIdentity(1e-15));
}

TEST(Siimu02AxisMap, StaticUnitReadingPlusOneGOnAxisOneIsGravityUpInImuFrame) {
  const ImuSample s = toImuSample(vectorMessage(), 5);
  EXPECT_EQ(s.frame, ImuFrame::kImuBody);
  EXPECT_EQ(s.t_ns, 5);
  EXPECT_NEAR(s.accel_mps2.z(), kStandardGravityMps2, 1e-6);
  EXPECT_NEAR(s.accel_mps2.head<2>().norm(), 0.0, 1e-12);
}

TEST(Siimu02AxisMap, RotationSenseAndInverse) {
  // A right-handed yaw to port (counter-clockwise seen from above, +z in the IMU body frame) is a
  // rotation about SiIMU02 axis 1 (up); with axis 1 up, axis 2 forward and axis 3 starboard, the
  // triad is left-handed, so the unit reports it as positive about axis 1.
  ImuSample yaw;
  yaw.gyro_radps = Eigen::Vector3d(0, 0, 0.5);
  yaw.accel_mps2 = Eigen::Vector3d(0, 0, kStandardGravityMps2);
  const Siimu02Message m = fromImuSample(yaw, 7);
  EXPECT_NEAR(m.rate_dps[0], 0.5 * 180.0 / M_PI, 1e-4);
  EXPECT_NEAR(m.rate_dps[1], 0.0, 1e-6);
  EXPECT_NEAR(m.rate_dps[2], 0.0, 1e-6);
  EXPECT_NEAR(m.accel_g[0], 1.0, 1e-6);
  // A roll to starboard (right-handed about +x forward) appears on axis 2 with the sign M gives.
  ImuSample roll;
  roll.gyro_radps = Eigen::Vector3d(0.2, 0, 0);
  const Siimu02Message r = fromImuSample(roll, 8);
  EXPECT_NEAR(r.rate_dps[1], 0.2 * 180.0 / M_PI, 1e-4);
  // Back again.
  const ImuSample back = toImuSample(m, 9);
  EXPECT_TRUE(back.gyro_radps.isApprox(yaw.gyro_radps, 1e-6));
  EXPECT_TRUE(back.accel_mps2.isApprox(yaw.accel_mps2, 1e-6));
}

TEST(Siimu02Decoder, SingleMessageDecodeExplainsRejection) {
  auto b = encodeSiimu02(vectorMessage());
  std::string why;
  EXPECT_TRUE(decodeSiimu02(b.data(), &why).has_value());
  b[10] ^= 0x01;
  EXPECT_FALSE(decodeSiimu02(b.data(), &why).has_value());
  EXPECT_EQ(why, "checksum mismatch");
  b[0] = 0;
  EXPECT_FALSE(decodeSiimu02(b.data(), &why).has_value());
  EXPECT_EQ(why, "header is not 0x55AA");
}

TEST(Siimu02Decoder, ChecksumValidNonFiniteValuesAreRejectedAndCounted) {
  // Hostile input: messages whose checksum is right but which carry NaN or inf. None may reach
  // the estimator; each is counted, and the count sequence goes on without a false gap.
  std::mt19937_64 rng(19);
  Siimu02Decoder dec;
  std::vector<Siimu02Message> got;
  const float bad[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                       -std::numeric_limits<float>::infinity()};
  for (std::uint16_t k = 0; k < 30; ++k) {
    Siimu02Message m = randomMessage(rng, k);
    if (k % 3 == 1) {
      std::array<float, 3>* triads[] = {&m.rate_dps, &m.quadrature_dps, &m.resonator_hz, &m.accel_g, &m.temperature_c};
      (*triads[k % 5])[k % 3] = bad[k % 3];
    }
    const auto b = encodeSiimu02(m);
    std::string why;
    EXPECT_EQ(decodeSiimu02(b.data(), &why).has_value(), k % 3 != 1);
    if (k % 3 == 1) {
      EXPECT_EQ(why, "a float field is not finite");
    }
    dec.push(b.data(), b.size(), got);
  }
  EXPECT_EQ(got.size(), 20U);
  EXPECT_EQ(dec.stats().good, 20U);
  EXPECT_EQ(dec.stats().non_finite, 10U);
  EXPECT_EQ(dec.stats().bad_checksum, 0U);
  EXPECT_EQ(dec.stats().garbage_bytes, 0U);
  EXPECT_EQ(dec.stats().count_gaps, 0U);
  EXPECT_EQ(dec.lastSequence(), 29U);
  for (const auto& m : got)
    for (float v : m.rate_dps) EXPECT_TRUE(std::isfinite(v));
}

}  // namespace
}  // namespace tamar::wire
