// Camera frames for a run, in the simulator's order: rendered ahead in a thread of their own
// (the pipelined run, docs/user-guide.md "Speed"), or read from a frame cache when it holds them.
//
//   FrameProducer p(make_renderer, cache, {.threaded = true, .max_ahead = 8});
//   p.submit(camera_event);   // as the simulator emits them; at most max_ahead not yet taken
//   ProducedFrame f = p.take();  // the oldest submitted, rendered (or cached); blocks until ready
//
// The renderer is made by `make_renderer` on first need, in the thread that renders (VTK and
// OSMesa must be created and used in one thread), and frames are rendered strictly in submit
// order, so every frame is bit-identical to the serial run's. A cache hit skips the renderer;
// since the renderer is stateful (motion blur from the previous pose, the sensor's auto
// exposure), a miss after hits first renders the skipped frames again (counted as catch-up).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "frame_cache.hpp"
#include "tamar/estimator/messages.hpp"
#include "tamar/scenes/renderer.hpp"
#include "tamar/sim/simulator.hpp"

namespace tamar::tools {

struct ProducedFrame {
  CameraFrame frame;       ///< what the estimators get (the image owns its pixels)
  cv::Mat labels;          ///< pixel classes when FrameProducer::Options::labels
  double render_ms = 0.0;  ///< the renderer's own timing (0 for a cache hit)
  bool cached = false;     ///< read from the frame cache
};

struct FrameProducerStats {
  std::uint64_t rendered = 0;  ///< frames rendered for their own sake
  std::uint64_t catch_up = 0;  ///< frames rendered again only to bring the renderer's state up to a miss
  std::uint64_t cached = 0;    ///< frames read from the cache
  double wait_ms = 0.0;        ///< time take() waited for a frame (the estimators idle)
};

class FrameProducer {
 public:
  using RendererFactory = std::function<std::unique_ptr<scenes::EstuaryRenderer>()>;
  struct Options {
    bool threaded = true;        ///< render in a thread of its own; false: in take(), in the caller's thread
    std::size_t max_ahead = 8;   ///< frames submitted and not yet taken (full() beyond)
    bool labels = false;         ///< also give (and cache) the pixel labels
    void validate() const;       ///< throws std::invalid_argument
  };

  /// `cache` may be null (no cache); it must outlive the producer and is used by its thread only.
  FrameProducer(RendererFactory make_renderer, FrameCache* cache, Options options);
  /// Stops the render thread (finishing the frame in hand) and joins it; the renderer is destroyed
  /// in that thread.
  ~FrameProducer();
  FrameProducer(const FrameProducer&) = delete;
  FrameProducer& operator=(const FrameProducer&) = delete;

  /// True when max_ahead frames are submitted and not yet taken.
  bool full() const { return submitted_ - taken_ >= options_.max_ahead; }
  /// Queues the next frame (throws std::logic_error when full()).
  void submit(const sim::CameraEvent& event);
  /// The oldest frame not yet taken (std::logic_error when none is submitted). An error of the
  /// renderer or the cache is rethrown here.
  ProducedFrame take();
  /// Counters (read after the last take()).
  FrameProducerStats stats() const;

 private:
  struct Job {
    std::size_t index;
    sim::CameraEvent event;
  };
  /// Frames the render thread keeps submitted to the renderer before it takes the oldest back.
  static constexpr std::size_t kRenderDepth = 3;
  ProducedFrame produce(const Job& job);
  std::optional<ProducedFrame> fromCache(const Job& job);  ///< a hit, counted; nullopt on a miss
  void renderLoop();

  RendererFactory make_renderer_;
  FrameCache* cache_;
  Options options_;
  std::size_t submitted_ = 0, taken_ = 0;  // caller's thread only
  double wait_ms_ = 0.0;                   // caller's thread only

  // The rendering side (the render thread, or take() when not threaded).
  std::unique_ptr<scenes::EstuaryRenderer> renderer_;  // not threaded only; the thread owns its own
  scenes::EstuaryRenderer* active_ = nullptr;           // the renderer produce() uses
  std::vector<sim::CameraEvent> history_;               // every submitted view, for catch-up
  std::size_t rendered_up_to_ = 0;                      // the renderer has rendered frames [0, this)
  FrameProducerStats counts_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  std::deque<ProducedFrame> done_;
  std::exception_ptr error_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace tamar::tools
