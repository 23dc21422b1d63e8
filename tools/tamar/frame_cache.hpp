// The frame cache: rendered camera frames on disk, so that a study that varies only the
// estimators renders each frame once (`tamar run|montecarlo --frame-cache DIR`, docs/user-guide.md
// "Render once, estimate many"). Independent of the simulator and the renderer: it stores what the
// estimators get (the grey image, and the pixel labels when asked for) with the view it was
// rendered for, and gives it back only when that view matches bit for bit.
//
//   DIR/<key>/key.txt          the canonical text the key hashes (checked on open)
//   DIR/<key>/<index>.frame    frame `index` (0 = the run's first frame), written atomically
//
// Entries are raw and lossless: a 192-byte header (magic, key, index, t_ns, frame_id,
// exposure_s, T_world_cam, size, labels flag), the grey bytes, the label bytes when present,
// and a 64-bit checksum of everything before it. A truncated or corrupt entry is a counted,
// logged miss (the caller renders the frame again and puts it back), never a wrong frame.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace tamar::tools {

/// The renderer's version in the key. Bump it with every change that can change a pixel or a
/// label of a rendered frame for the same scenario and camera poses: scenes/ (geometry, textures,
/// shading, water, the Flea3 sensor), the defaults of the scenario's `scene:`, `camera:` and
/// `waves:` sections, the wave field, and renderCameraFrame. (Camera poses are checked per frame,
/// so physics changes need no bump.)
constexpr int kFrameRendererVersion = 6;  // 2: per-vertex log depth on detail meshes; 3: the uplands; 4: sky seam; 5: viaduct; 6: far strip per vertex, draw order

/// What a cache entry belongs to: the hash of a canonical text (see frameCacheKeyFor).
struct FrameCacheKey {
  std::string text;    ///< the canonical text hashed
  std::uint64_t hash = 0;
  std::string hex;     ///< 16 hex digits: the folder of the entries

  static FrameCacheKey fromText(std::string text);
};

/// 64-bit FNV-1a of a byte string (the key's hash).
std::uint64_t fnv1a64(const void* data, std::size_t n);

/// The camera view a frame was rendered for; a cached frame is used only for the same view.
struct FrameView {
  std::int64_t t_ns = 0;
  std::uint64_t frame_id = 0;
  double exposure_s = 0.0;
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
};

/// True when every field is bit-identical.
bool sameView(const FrameView& a, const FrameView& b);

struct CachedFrame {
  FrameView view;
  cv::Mat grey;    ///< CV_8UC1, what the estimators get
  cv::Mat labels;  ///< CV_8UC1 pixel classes, or empty when not stored
};

/// What the cache did (counters of one FrameCache object).
struct FrameCacheStats {
  std::uint64_t hits = 0;          ///< valid entries given back
  std::uint64_t absent = 0;        ///< no entry yet
  std::uint64_t corrupt = 0;       ///< truncated or corrupt entries (logged; re-rendered by the caller)
  std::uint64_t stale = 0;         ///< valid entries for another view (logged)
  std::uint64_t no_labels = 0;     ///< valid entries without the labels that were asked for
  std::uint64_t writes = 0;        ///< entries written
  std::uint64_t write_failures = 0;  ///< entries that could not be written (logged; the run goes on)
  std::uint64_t bytes_written = 0;
  std::uint64_t misses() const { return absent + corrupt + stale + no_labels; }
};

/// One key's entries under a cache folder. Safe to share the folder between processes (MPI
/// ranks): every entry is written to a temporary file and renamed into place, so a reader sees
/// a whole entry or none. One object is used by one thread at a time.
class FrameCache {
 public:
  /// Opens (creating) root/<key.hex>/. Throws std::runtime_error naming the folder when it
  /// cannot be created. When the folder's key.txt holds another text (a hash collision or a
  /// hand-edited cache) the cache is disabled for this object, with a warning: every get misses
  /// and put writes nothing.
  FrameCache(std::filesystem::path root, FrameCacheKey key);

  /// Frame `index` when a valid entry for exactly `expected` is there (with labels when
  /// `need_labels`); otherwise nullopt, counted in stats() (a corrupt or stale entry also logs
  /// a warning with its path and why).
  std::optional<CachedFrame> get(std::size_t index, const FrameView& expected, bool need_labels);
  /// Stores frame `index` (replacing what was there). A failure to write is counted and logged.
  void put(std::size_t index, const CachedFrame& frame);

  const FrameCacheStats& stats() const { return stats_; }
  const FrameCacheKey& key() const { return key_; }
  bool enabled() const { return enabled_; }
  const std::filesystem::path& root() const { return root_; }
  /// root/<key.hex>: where this key's entries are.
  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path entryPath(std::size_t index) const;

  /// Bytes of the regular files under `dir` (0 when it does not exist).
  static std::uint64_t sizeBytes(const std::filesystem::path& dir);

 private:
  std::filesystem::path root_, dir_;
  FrameCacheKey key_;
  bool enabled_ = true;
  FrameCacheStats stats_;
};

}  // namespace tamar::tools
