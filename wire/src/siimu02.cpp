#include "tamar/wire/siimu02.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <numbers>

namespace tamar::wire {
namespace {

void putU16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 8);
  p[1] = static_cast<std::uint8_t>(v & 0xFF);
}

std::uint16_t getU16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>((static_cast<unsigned>(p[0]) << 8) | p[1]);
}

void putF32(std::uint8_t* p, float f) {
  const auto v = std::bit_cast<std::uint32_t>(f);
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>((v >> 16) & 0xFF);
  p[2] = static_cast<std::uint8_t>((v >> 8) & 0xFF);
  p[3] = static_cast<std::uint8_t>(v & 0xFF);
}

float getF32(const std::uint8_t* p) {
  const std::uint32_t v = (static_cast<std::uint32_t>(p[0]) << 24) | (static_cast<std::uint32_t>(p[1]) << 16) |
                          (static_cast<std::uint32_t>(p[2]) << 8) | static_cast<std::uint32_t>(p[3]);
  return std::bit_cast<float>(v);
}

constexpr std::size_t kAxisBytes = 20;
constexpr std::size_t kFirstAxis = 4;
constexpr std::size_t kStatusOffset = 64;
constexpr std::size_t kChecksumOffset = 66;

bool isHeader(const std::uint8_t* p) { return p[0] == kSiimu02Header0 && p[1] == kSiimu02Header1; }

}  // namespace

std::uint16_t siimu02Checksum(const std::uint8_t* bytes66) {
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < kChecksumOffset; i += 2) sum += getU16(bytes66 + i);
  return static_cast<std::uint16_t>((0x10000U - (sum & 0xFFFFU)) & 0xFFFFU);
}

std::array<std::uint8_t, kSiimu02MessageBytes> encodeSiimu02(const Siimu02Message& msg) {
  std::array<std::uint8_t, kSiimu02MessageBytes> out{};
  out[0] = kSiimu02Header0;
  out[1] = kSiimu02Header1;
  putU16(&out[2], msg.count);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    std::uint8_t* p = &out[kFirstAxis + axis * kAxisBytes];
    putF32(p + 0, msg.rate_dps[axis]);
    putF32(p + 4, msg.quadrature_dps[axis]);
    putF32(p + 8, msg.resonator_hz[axis]);
    putF32(p + 12, msg.accel_g[axis]);
    putF32(p + 16, msg.temperature_c[axis]);
  }
  putU16(&out[kStatusOffset], msg.status);
  putU16(&out[kChecksumOffset], siimu02Checksum(out.data()));
  return out;
}

namespace {
bool isFinite(const Siimu02Message& m) {
  for (const auto* triad : {&m.rate_dps, &m.quadrature_dps, &m.resonator_hz, &m.accel_g, &m.temperature_c})
    for (float v : *triad)
      if (!std::isfinite(v)) return false;
  return true;
}

bool checksumValid(const std::uint8_t* bytes68) {
  return siimu02Checksum(bytes68) == getU16(bytes68 + kChecksumOffset);
}
}  // namespace

std::optional<Siimu02Message> decodeSiimu02(const std::uint8_t* bytes68, std::string* why) {
  if (!isHeader(bytes68)) {
    if (why) *why = "header is not 0x55AA";
    return std::nullopt;
  }
  const std::uint16_t expected = siimu02Checksum(bytes68);
  const std::uint16_t got = getU16(bytes68 + kChecksumOffset);
  if (expected != got) {
    if (why) *why = "checksum mismatch";
    return std::nullopt;
  }
  Siimu02Message msg;
  msg.count = getU16(bytes68 + 2);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const std::uint8_t* p = bytes68 + kFirstAxis + axis * kAxisBytes;
    msg.rate_dps[axis] = getF32(p + 0);
    msg.quadrature_dps[axis] = getF32(p + 4);
    msg.resonator_hz[axis] = getF32(p + 8);
    msg.accel_g[axis] = getF32(p + 12);
    msg.temperature_c[axis] = getF32(p + 16);
  }
  msg.status = getU16(bytes68 + kStatusOffset);
  if (!isFinite(msg)) {
    if (why) *why = "a float field is not finite";
    return std::nullopt;
  }
  return msg;
}

void Siimu02Decoder::push(const std::uint8_t* data, std::size_t n, std::vector<Siimu02Message>& out) {
  if (n > 0 && data != nullptr) buffer_.insert(buffer_.end(), data, data + n);
  std::size_t pos = 0;
  const std::size_t size = buffer_.size();
  while (pos + 1 < size) {
    if (!isHeader(&buffer_[pos])) {
      ++stats_.garbage_bytes;
      ++pos;
      continue;
    }
    if (size - pos < kSiimu02MessageBytes) break;  // wait for the rest of the message
    auto msg = decodeSiimu02(&buffer_[pos]);
    if (!msg && checksumValid(&buffer_[pos])) {
      // Framed and checksum-valid, but a value is NaN/inf: the whole message is rejected and
      // counted; its count still advances the sequence (it arrived: nothing was lost in transit).
      ++stats_.non_finite;
      const std::uint16_t count = getU16(&buffer_[pos + 2]);
      advanceCount(count);
      pos += kSiimu02MessageBytes;
      continue;
    }
    if (!msg) {
      // A bad candidate: drop its first byte only, since a real header may start inside it.
      ++stats_.bad_checksum;
      ++stats_.garbage_bytes;
      ++pos;
      continue;
    }
    advanceCount(msg->count);
    ++stats_.good;
    out.push_back(*msg);
    pos += kSiimu02MessageBytes;
  }
  // A lone trailing byte that is not 0x55 can never start a header.
  if (pos + 1 == size && buffer_[pos] != kSiimu02Header0) {
    ++stats_.garbage_bytes;
    ++pos;
  }
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(pos));
}

void Siimu02Decoder::advanceCount(std::uint16_t count) {
  if (have_count_) {
    const auto step = static_cast<std::uint16_t>(count - last_count_);
    if (step != 1) {
      ++stats_.count_gaps;
      // A jump: the messages in between (mod 65536) were lost. Step 0 is a repeat: nothing lost.
      if (step != 0) stats_.missing_messages += static_cast<std::uint16_t>(step - 1);
    }
    sequence_ += step;
  } else {
    sequence_ = count;
  }
  have_count_ = true;
  last_count_ = count;
}

Eigen::Matrix3d siimu02AxisMap() {
  Eigen::Matrix3d M;
  // Columns are the SiIMU02 axes 1, 2, 3 written in the IMU body frame (x fwd, y port, z up):
  // axis 1 = +z (up), axis 2 = +x (forward), axis 3 = -y (starboard). det M = -1.
  M << 0, 1, 0,  //
      0, 0, -1,  //
      1, 0, 0;
  return M;
}

ImuSample toImuSample(const Siimu02Message& msg, TimeNs t_ns) { return toImuSample(msg, t_ns, msg.count); }

ImuSample toImuSample(const Siimu02Message& msg, TimeNs t_ns, std::uint32_t sequence) {
  constexpr double kDegToRad = std::numbers::pi / 180.0;
  const Eigen::Vector3d rate_siimu_dps(msg.rate_dps[0], msg.rate_dps[1], msg.rate_dps[2]);
  const Eigen::Vector3d accel_siimu_g(msg.accel_g[0], msg.accel_g[1], msg.accel_g[2]);
  const Eigen::Matrix3d M = siimu02AxisMap();
  ImuSample s;
  s.t_ns = t_ns;
  s.gyro_radps = M * rate_siimu_dps * kDegToRad;
  s.accel_mps2 = M * accel_siimu_g * kStandardGravityMps2;
  s.frame = ImuFrame::kImuBody;
  s.sequence = sequence;
  return s;
}

Siimu02Message fromImuSample(const ImuSample& sample, std::uint16_t count, const Siimu02Housekeeping& hk) {
  constexpr double kRadToDeg = 180.0 / std::numbers::pi;
  Eigen::Vector3d gyro = sample.gyro_radps;
  Eigen::Vector3d accel = sample.accel_mps2;
  if (sample.frame == ImuFrame::kImuBody) {
    const Eigen::Matrix3d Mt = siimu02AxisMap().transpose();  // M is orthogonal: M^-1 = M^T
    gyro = Mt * gyro;
    accel = Mt * accel;
  }
  Siimu02Message msg;
  msg.count = count;
  for (int i = 0; i < 3; ++i) {
    msg.rate_dps[i] = static_cast<float>(gyro[i] * kRadToDeg);
    msg.accel_g[i] = static_cast<float>(accel[i] / kStandardGravityMps2);
  }
  msg.quadrature_dps = hk.quadrature_dps;
  msg.resonator_hz = hk.resonator_hz;
  msg.temperature_c = hk.temperature_c;
  msg.status = hk.status;
  return msg;
}

}  // namespace tamar::wire
