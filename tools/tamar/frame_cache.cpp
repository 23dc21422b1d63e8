#include "frame_cache.hpp"

#include "atomic_file.hpp"

#include <spdlog/spdlog.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace tamar::tools {
namespace {

constexpr char kMagic[8] = {'T', 'A', 'M', 'A', 'R', 'F', 'C', '1'};
constexpr int kMaxSidePx = 16384;

/// The fixed header of an entry (native byte order; 192 bytes, no padding).
struct Header {
  char magic[8];
  std::uint64_t key_hash;
  std::uint64_t index;
  std::int64_t t_ns;
  std::uint64_t frame_id;
  double exposure_s;
  double T_world_cam[16];  ///< column-major 4x4
  std::int32_t rows, cols;
  std::int32_t has_labels;
  std::int32_t reserved;
};
static_assert(sizeof(Header) == 192, "the entry header is 192 bytes");

/// Word-wise FNV-style running checksum: every 8-byte word is xor-ed in and multiplied by an
/// odd constant (a bijection), so any change of a single word changes the result.
class Checksum {
 public:
  void add(const void* data, std::size_t n) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      std::uint64_t w;
      std::memcpy(&w, p + i, 8);
      h_ = (h_ ^ w) * 0x100000001b3ULL;
    }
    for (; i < n; ++i) h_ = (h_ ^ p[i]) * 0x100000001b3ULL;
    length_ += n;
  }
  std::uint64_t value() const {
    std::uint64_t z = h_ ^ length_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
  std::uint64_t length_ = 0;
};

void poseToArray(const Eigen::Isometry3d& T, double out[16]) {
  const Eigen::Matrix4d& m = T.matrix();
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) out[c * 4 + r] = m(r, c);
}

Eigen::Isometry3d poseFromArray(const double a[16]) {
  Eigen::Isometry3d T;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) T.matrix()(r, c) = a[c * 4 + r];
  return T;
}

}  // namespace

std::uint64_t fnv1a64(const void* data, std::size_t n) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001b3ULL;
  return h;
}

FrameCacheKey FrameCacheKey::fromText(std::string text) {
  FrameCacheKey k;
  k.hash = fnv1a64(text.data(), text.size());
  k.text = std::move(text);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(k.hash));
  k.hex = hex;
  return k;
}

bool sameView(const FrameView& a, const FrameView& b) {
  if (a.t_ns != b.t_ns || a.frame_id != b.frame_id) return false;
  if (std::memcmp(&a.exposure_s, &b.exposure_s, sizeof(double)) != 0) return false;
  double pa[16], pb[16];
  poseToArray(a.T_world_cam, pa);
  poseToArray(b.T_world_cam, pb);
  return std::memcmp(pa, pb, sizeof pa) == 0;
}

FrameCache::FrameCache(std::filesystem::path root, FrameCacheKey key)
    : root_(std::move(root)), dir_(root_ / key.hex), key_(std::move(key)) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_))
    throw std::runtime_error("frame cache: cannot create the folder " + dir_.string() +
                             (ec ? ": " + ec.message() : std::string()));
  const auto key_file = dir_ / "key.txt";
  if (std::filesystem::exists(key_file)) {
    const std::string have = readWholeFile(key_file);
    if (have != key_.text) {
      spdlog::warn("frame cache: {} belongs to another key (a hash collision or an edited cache); "
                   "the cache is not used for this run",
                   key_file.string());
      enabled_ = false;
    }
    return;
  }
  std::string why;
  if (!writeFileAtomically(key_file, [&](std::ofstream& f) { return static_cast<bool>(f << key_.text); }, &why))
    throw std::runtime_error("frame cache: " + why);
}

std::filesystem::path FrameCache::entryPath(std::size_t index) const {
  char name[32];
  std::snprintf(name, sizeof name, "%06zu.frame", index);
  return dir_ / name;
}

std::optional<CachedFrame> FrameCache::get(std::size_t index, const FrameView& expected, bool need_labels) {
  if (!enabled_) {
    ++stats_.absent;
    return std::nullopt;
  }
  const auto path = entryPath(index);
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    ++stats_.absent;
    return std::nullopt;
  }
  const auto corrupt = [&](const std::string& why) -> std::optional<CachedFrame> {
    ++stats_.corrupt;
    spdlog::warn("frame cache: {} is corrupt ({}); rendering the frame again", path.string(), why);
    return std::nullopt;
  };
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(path, ec);
  if (ec) return corrupt("cannot size it: " + ec.message());
  Header h{};
  if (!f.read(reinterpret_cast<char*>(&h), sizeof h)) return corrupt("shorter than its header");
  if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0) return corrupt("not a frame cache entry");
  if (h.key_hash != key_.hash || h.index != index) return corrupt("key or index does not match its name");
  if (h.rows <= 0 || h.cols <= 0 || h.rows > kMaxSidePx || h.cols > kMaxSidePx || (h.has_labels != 0 && h.has_labels != 1))
    return corrupt("implausible header");
  const std::uint64_t pixels = static_cast<std::uint64_t>(h.rows) * static_cast<std::uint64_t>(h.cols);
  const std::uint64_t expected_size = sizeof h + pixels * (h.has_labels ? 2 : 1) + sizeof(std::uint64_t);
  if (file_size != expected_size)
    return corrupt(std::to_string(file_size) + " bytes where the header says " + std::to_string(expected_size));
  CachedFrame out;
  out.view.t_ns = h.t_ns;
  out.view.frame_id = h.frame_id;
  out.view.exposure_s = h.exposure_s;
  out.view.T_world_cam = poseFromArray(h.T_world_cam);
  out.grey.create(h.rows, h.cols, CV_8UC1);
  Checksum sum;
  sum.add(&h, sizeof h);
  if (!f.read(reinterpret_cast<char*>(out.grey.data), static_cast<std::streamsize>(pixels))) return corrupt("truncated");
  sum.add(out.grey.data, pixels);
  if (h.has_labels) {
    out.labels.create(h.rows, h.cols, CV_8UC1);
    if (!f.read(reinterpret_cast<char*>(out.labels.data), static_cast<std::streamsize>(pixels)))
      return corrupt("truncated");
    sum.add(out.labels.data, pixels);
  }
  std::uint64_t stored = 0;
  if (!f.read(reinterpret_cast<char*>(&stored), sizeof stored)) return corrupt("truncated");
  if (stored != sum.value()) return corrupt("checksum mismatch");
  if (!sameView(out.view, expected)) {
    ++stats_.stale;
    spdlog::warn("frame cache: {} was rendered for another camera view (frame {} at t {} ns); rendering it again",
                 path.string(), h.frame_id, h.t_ns);
    return std::nullopt;
  }
  if (need_labels && !h.has_labels) {
    ++stats_.no_labels;
    return std::nullopt;
  }
  if (!need_labels) out.labels.release();
  ++stats_.hits;
  return out;
}

void FrameCache::put(std::size_t index, const CachedFrame& frame) {
  if (!enabled_) return;
  if (frame.grey.type() != CV_8UC1 || frame.grey.empty() || frame.grey.rows > kMaxSidePx || frame.grey.cols > kMaxSidePx)
    throw std::invalid_argument("frame cache: put needs a CV_8UC1 image");
  const bool labels = !frame.labels.empty();
  if (labels && (frame.labels.type() != CV_8UC1 || frame.labels.size() != frame.grey.size()))
    throw std::invalid_argument("frame cache: labels must be CV_8UC1 of the image's size");
  const cv::Mat grey = frame.grey.isContinuous() ? frame.grey : frame.grey.clone();
  const cv::Mat lab = !labels || frame.labels.isContinuous() ? frame.labels : frame.labels.clone();
  Header h{};
  std::memcpy(h.magic, kMagic, sizeof kMagic);
  h.key_hash = key_.hash;
  h.index = index;
  h.t_ns = frame.view.t_ns;
  h.frame_id = frame.view.frame_id;
  h.exposure_s = frame.view.exposure_s;
  poseToArray(frame.view.T_world_cam, h.T_world_cam);
  h.rows = grey.rows;
  h.cols = grey.cols;
  h.has_labels = labels ? 1 : 0;
  const std::size_t pixels = grey.total();
  Checksum sum;
  sum.add(&h, sizeof h);
  sum.add(grey.data, pixels);
  if (labels) sum.add(lab.data, pixels);
  const std::uint64_t check = sum.value();
  std::string why;
  const bool ok = writeFileAtomically(
      entryPath(index),
      [&](std::ofstream& f) {
        f.write(reinterpret_cast<const char*>(&h), sizeof h);
        f.write(reinterpret_cast<const char*>(grey.data), static_cast<std::streamsize>(pixels));
        if (labels) f.write(reinterpret_cast<const char*>(lab.data), static_cast<std::streamsize>(pixels));
        f.write(reinterpret_cast<const char*>(&check), sizeof check);
        return static_cast<bool>(f);
      },
      &why);
  if (!ok) {
    if (stats_.write_failures++ == 0) spdlog::warn("frame cache: {} (the run goes on without caching it)", why);
    return;
  }
  ++stats_.writes;
  stats_.bytes_written += sizeof h + pixels * (labels ? 2 : 1) + sizeof check;
}

std::uint64_t FrameCache::sizeBytes(const std::filesystem::path& dir) {
  std::uint64_t total = 0;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return 0;
  // Entries may come and go while we look (other ranks): errors skip the file.
  for (auto it = std::filesystem::recursive_directory_iterator(dir, ec); !ec && it != std::filesystem::recursive_directory_iterator();
       it.increment(ec)) {
    std::error_code fe;
    if (it->is_regular_file(fe)) {
      const auto s = it->file_size(fe);
      if (!fe) total += s;
    }
  }
  return total;
}

}  // namespace tamar::tools
