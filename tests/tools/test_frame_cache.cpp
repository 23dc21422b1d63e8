// The frame cache (tools/tamar/frame_cache.hpp) and the frame producer in front of it, without
// rendering: entries round-trip bit for bit, bad entries are counted misses (never a wrong
// frame), writes are atomic under concurrent writers, and the key ignores only `estimator:`.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <thread>

#include "frame_cache.hpp"
#include "frame_pipeline.hpp"
#include "scenario_setup.hpp"

namespace {

namespace fs = std::filesystem;
using tamar::tools::CachedFrame;
using tamar::tools::FrameCache;
using tamar::tools::FrameCacheKey;
using tamar::tools::FrameView;

fs::path tempDir(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("tamar_test_fc_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}

FrameView viewAt(int i) {
  FrameView v;
  v.t_ns = 50'000'000LL * i;
  v.frame_id = static_cast<std::uint64_t>(i);
  v.exposure_s = 0.005;
  v.T_world_cam = Eigen::Translation3d(1.0 * i, -2.0, 0.5) * Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitZ());
  return v;
}

cv::Mat noise(int rows, int cols, unsigned seed) {
  cv::Mat m(rows, cols, CV_8UC1);
  std::mt19937 rng(seed);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(rng() & 0xff);
  return m;
}

bool sameBytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

FrameCacheKey key() { return FrameCacheKey::fromText("test key\n"); }

TEST(FrameCache, EntriesRoundTripBitForBit) {
  const auto root = tempDir("roundtrip");
  FrameCache cache(root, key());
  EXPECT_FALSE(cache.get(0, viewAt(0), false));
  EXPECT_EQ(cache.stats().absent, 1u);
  const cv::Mat grey = noise(48, 64, 1), labels = noise(48, 64, 2);
  cache.put(0, CachedFrame{viewAt(0), grey, {}});
  cache.put(1, CachedFrame{viewAt(1), grey, labels});
  const auto a = cache.get(0, viewAt(0), false);
  ASSERT_TRUE(a);
  EXPECT_TRUE(sameBytes(a->grey, grey));
  EXPECT_TRUE(a->labels.empty());
  EXPECT_TRUE(tamar::tools::sameView(a->view, viewAt(0)));
  const auto b = cache.get(1, viewAt(1), true);
  ASSERT_TRUE(b);
  EXPECT_TRUE(sameBytes(b->grey, grey));
  EXPECT_TRUE(sameBytes(b->labels, labels));
  // An entry without labels is a miss when labels are asked for.
  EXPECT_FALSE(cache.get(0, viewAt(0), true));
  EXPECT_EQ(cache.stats().no_labels, 1u);
  EXPECT_EQ(cache.stats().hits, 2u);
  EXPECT_EQ(cache.stats().writes, 2u);
  // No temporary files are left behind; the reported size is the entries plus key.txt.
  std::uint64_t files = 0;
  for (const auto& e : fs::directory_iterator(cache.dir())) {
    EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
    ++files;
  }
  EXPECT_EQ(files, 3u);
  EXPECT_EQ(FrameCache::sizeBytes(root), cache.stats().bytes_written + fs::file_size(cache.dir() / "key.txt"));
  // Another object on the same folder (a later run, another rank) reads them.
  FrameCache again(root, key());
  EXPECT_TRUE(again.get(1, viewAt(1), true));
  fs::remove_all(root);
}

TEST(FrameCache, TruncatedCorruptAndStaleEntriesAreCountedMisses) {
  const auto root = tempDir("bad");
  FrameCache cache(root, key());
  const cv::Mat grey = noise(30, 40, 3);
  for (int i = 0; i < 5; ++i) cache.put(static_cast<std::size_t>(i), CachedFrame{viewAt(i), grey, {}});
  const auto size = fs::file_size(cache.entryPath(0));
  fs::resize_file(cache.entryPath(0), size - 100);  // truncated in the pixels
  fs::resize_file(cache.entryPath(1), 10);          // truncated in the header
  {  // one pixel byte changed
    std::fstream f(cache.entryPath(2), std::ios::in | std::ios::out | std::ios::binary);
    const auto at = static_cast<std::streamoff>(size / 2);
    f.seekg(at);
    const char c = static_cast<char>(f.get());
    f.seekp(at);
    f.put(static_cast<char>(c ^ 0x5a));
  }
  std::ofstream(cache.entryPath(3), std::ios::binary | std::ios::trunc) << "not a frame";
  for (int i = 0; i < 4; ++i) EXPECT_FALSE(cache.get(static_cast<std::size_t>(i), viewAt(i), false)) << i;
  EXPECT_EQ(cache.stats().corrupt, 4u);
  // A valid entry for another view (the camera moved by one ulp) is stale, not used.
  FrameView moved = viewAt(4);
  moved.T_world_cam.translation().x() = std::nextafter(moved.T_world_cam.translation().x(), 1e9);
  EXPECT_FALSE(cache.get(4, moved, false));
  EXPECT_EQ(cache.stats().stale, 1u);
  EXPECT_TRUE(cache.get(4, viewAt(4), false));
  // An entry put back over a bad one is good again.
  cache.put(0, CachedFrame{viewAt(0), grey, {}});
  EXPECT_TRUE(cache.get(0, viewAt(0), false));
  // Entries are tied to their key and index: a file copied under another name is rejected.
  fs::copy_file(cache.entryPath(4), cache.entryPath(7));
  EXPECT_FALSE(cache.get(7, viewAt(4), false));
  EXPECT_EQ(cache.stats().corrupt, 5u);
  fs::remove_all(root);
}

TEST(FrameCache, AKeyTextThatDoesNotMatchDisablesTheCache) {
  const auto root = tempDir("collision");
  const FrameCacheKey k = key();
  fs::create_directories(root / k.hex);
  std::ofstream(root / k.hex / "key.txt") << "some other key\n";
  FrameCache cache(root, k);
  EXPECT_FALSE(cache.enabled());
  cache.put(0, CachedFrame{viewAt(0), noise(8, 8, 4), {}});
  EXPECT_FALSE(fs::exists(cache.entryPath(0)));
  EXPECT_FALSE(cache.get(0, viewAt(0), false));
  fs::remove_all(root);
}

TEST(FrameCache, AFolderThatCannotBeMadeIsAClearError) {
  const auto file = tempDir("notadir");
  std::ofstream(file) << "x";
  try {
    FrameCache cache(file / "sub", key());
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("frame cache"), std::string::npos) << e.what();
  }
  fs::remove_all(file);
}

TEST(FrameCache, ConcurrentWritersNeverLeaveAPartialEntry) {
  const auto root = tempDir("atomic");
  const cv::Mat grey = noise(200, 300, 5);
  std::atomic<bool> stop{false};
  std::atomic<int> bad{0}, hits{0};
  auto writer = [&] {
    FrameCache c(root, key());
    for (int n = 0; n < 60; ++n) c.put(0, CachedFrame{viewAt(0), grey, {}});
  };
  std::thread w1(writer), w2(writer);
  std::thread reader([&] {
    FrameCache c(root, key());
    while (!stop) {
      if (const auto f = c.get(0, viewAt(0), false)) {
        ++hits;
        if (!sameBytes(f->grey, grey)) ++bad;
      }
    }
    bad += static_cast<int>(c.stats().corrupt);
  });
  w1.join();
  w2.join();
  stop = true;
  reader.join();
  EXPECT_EQ(bad.load(), 0);
  FrameCache c(root, key());
  EXPECT_TRUE(c.get(0, viewAt(0), false));
  for (const auto& e : fs::directory_iterator(c.dir())) EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
  fs::remove_all(root);
}

TEST(FrameCacheKey, IgnoresOnlyTheEstimatorSection) {
  using tamar::tools::frameCacheKeyFor;
  const auto base = frameCacheKeyFor("halton_quay", {"duration_s=5"}, 3);
  EXPECT_EQ(base.hex.size(), 16u);
  EXPECT_EQ(base.hash, frameCacheKeyFor("halton_quay", {"duration_s=5", "estimator.paper.tracker.max_features=250"}, 3).hash);
  EXPECT_NE(base.hash, frameCacheKeyFor("halton_quay", {"duration_s=5"}, 4).hash);
  EXPECT_NE(base.hash, frameCacheKeyFor("halton_quay", {"duration_s=5", "scene.landmark_s_m=90"}, 3).hash);
  EXPECT_NE(base.hash, frameCacheKeyFor("halton_quay", {"duration_s=5", "camera.exposure_s=0.004"}, 3).hash);
  EXPECT_NE(base.text.find("renderer_version"), std::string::npos);
  EXPECT_EQ(base.text.find("estimator"), std::string::npos) << base.text;
}

TEST(FrameCacheKey, CanonicalTextIgnoresLayoutAndKeyOrder) {
  using tamar::tools::canonicalYaml;
  EXPECT_EQ(canonicalYaml(YAML::Load("{b: 1, a: [x, {d: 2, c: 3}]}")),
            canonicalYaml(YAML::Load("a:\n  - x\n  - c: 3\n    d: 2\nb: 1\n")));
  EXPECT_NE(canonicalYaml(YAML::Load("{a: 1}")), canonicalYaml(YAML::Load("{a: 2}")));
  EXPECT_NE(canonicalYaml(YAML::Load("{a: [1, 2]}")), canonicalYaml(YAML::Load("{a: '[1, 2]'}")));
}

// The producer in front of a full cache needs no renderer; a bad entry then makes it render
// (here: a factory that fails), and the error reaches take() instead of hanging or crashing.
TEST(FrameProducer, ServesCachedFramesInOrderAndReportsRenderErrors) {
  const auto root = tempDir("producer");
  FrameCache fill(root, key());
  std::vector<cv::Mat> images;
  for (int i = 0; i < 12; ++i) {
    images.push_back(noise(20, 30, 100 + static_cast<unsigned>(i)));
    fill.put(static_cast<std::size_t>(i), CachedFrame{viewAt(i), images.back(), {}});
  }
  fs::resize_file(fill.entryPath(9), 50);
  for (bool threaded : {false, true}) {
    FrameCache cache(root, key());
    int factory_calls = 0;
    tamar::tools::FrameProducer producer(
        [&]() -> std::unique_ptr<tamar::scenes::EstuaryRenderer> {
          ++factory_calls;
          throw std::runtime_error("no renderer in this test");
        },
        &cache, {threaded, 3, false});
    int next_submit = 0;
    for (int i = 0; i < 9; ++i) {
      while (next_submit < 12 && !producer.full()) {
        tamar::sim::CameraEvent e;
        const FrameView v = viewAt(next_submit++);
        e.t_ns = v.t_ns;
        e.frame_id = v.frame_id;
        e.exposure_s = v.exposure_s;
        e.T_world_cam = v.T_world_cam;
        producer.submit(e);
      }
      const auto f = producer.take();
      EXPECT_TRUE(f.cached);
      EXPECT_EQ(f.frame.frame_id, static_cast<std::uint64_t>(i));
      EXPECT_TRUE(sameBytes(f.frame.image, images[static_cast<std::size_t>(i)])) << i;
    }
    EXPECT_THROW(producer.take(), std::runtime_error) << "threaded " << threaded;
    EXPECT_EQ(factory_calls, 1);
    EXPECT_EQ(producer.stats().cached, 9u);
  }  // the destructor returns with frames still queued
  fs::remove_all(root);
}

}  // namespace
