// Rendering ahead of a paced camera in bounded memory (`tamar emit all`): a producer thread asks a
// FrameProducer for the route's frames in time order and puts them into a FrameRing of fixed
// capacity; the GigE camera emitter takes them out when they are due. Memory is the ring's
// capacity, whatever the route's length. The producer is created, used and destroyed on the
// render thread only (VTK/OSMesa contexts belong to one thread).
//
// Falling behind real time is counted, never silent: a frame that enters the ring after the
// instant the camera wanted it (its trigger, `lead_ms` before due) is late, its lag is how long
// after its due time it was ready; a frame whose turn comes when it could no longer be sent
// within `max_lag_ms` of its due time is skipped (not rendered, counted), so the renderer catches
// up instead of drifting further behind.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "tamar/estimator/messages.hpp"

namespace tamar::hil {

/// A frame to serve `due_ns` after the emitter's start; frame.t_ns is its device timestamp.
struct PacedFrame {
  TimeNs due_ns = 0;
  CameraFrame frame;
};

/// A fixed-capacity FIFO of frames between one producer thread and one consumer thread.
class FrameRing {
 public:
  explicit FrameRing(std::size_t capacity);
  FrameRing(const FrameRing&) = delete;
  FrameRing& operator=(const FrameRing&) = delete;

  /// Producer: blocks while the ring is full; false (frame not queued) once close()d.
  bool push(PacedFrame frame);
  /// Producer: no more frames will come.
  void finish();
  /// Consumer: stop the producer (a blocked push returns false) and drop what is queued.
  void close();

  /// Consumer: the due time of the oldest queued frame, nullopt when none is queued.
  std::optional<TimeNs> frontDue() const;
  /// Consumer: takes the oldest frame; false when none is queued.
  bool pop(PacedFrame& out);
  /// Finished and empty: no frame now or later.
  bool ended() const;
  /// Waits until the ring is full, the producer finished, or `until_ns` (CLOCK_MONOTONIC) passed.
  void waitFullOrFinished(TimeNs until_ns) const;

  std::size_t capacity() const { return capacity_; }
  std::size_t size() const;
  std::size_t maxOccupancy() const;  ///< the most frames queued at once
  std::uint64_t pushed() const;
  bool finished() const;

 private:
  const std::size_t capacity_;
  mutable std::mutex m_;
  mutable std::condition_variable cv_;
  std::deque<PacedFrame> q_;
  bool finished_ = false, closed_ = false;
  std::size_t max_occupancy_ = 0;
  std::uint64_t pushed_ = 0;
};

/// One frame the route will show: when (simulation time, mid-exposure) and which. What the frame
/// shows (the pose, the scene) is the producer's business: the bench never sees the simulator.
struct FrameRequest {
  TimeNs t_ns = 0;
  std::uint64_t frame_id = 0;
};

/// Where a streamed route's frames come from, asked in time order from one thread: the renderer
/// (tools' RenderedRoute) now; a frame cache (keyed by the scenario and the frame's t_ns) could
/// serve frameFor later.
class FrameProducer {
 public:
  virtual ~FrameProducer() = default;
  /// The route's next frame, nullopt after the last.
  virtual std::optional<FrameRequest> nextEvent() = 0;
  /// The frame of `request`, the one nextEvent() returned last (a request may be skipped, never
  /// asked out of order): CV_8UC1, t_ns = request.t_ns (simulation time), frame_id, exposure.
  virtual CameraFrame frameFor(const FrameRequest& request) = 0;
};

struct RenderAheadOptions {
  std::size_t ring_frames = 64;   ///< ring capacity (800x600 grey: 480 KB a frame, 31 MB; 3.2 s at 20 Hz)
  int lead_ms = 30;               ///< the camera triggers a frame this long before due (as GigeCameraEmitterOptions)
  int first_lead_ms = 150;
  int max_lag_ms = 1000;          ///< a frame that cannot be ready this long after due is skipped
  void validate() const;          ///< throws std::invalid_argument naming the field
};

/// What the render thread did (a consistent snapshot).
struct RenderAheadStats {
  std::uint64_t events = 0;      ///< camera events taken from the producer
  std::uint64_t rendered = 0;    ///< frames produced into the ring
  std::uint64_t late = 0;        ///< entered the ring after the camera's trigger instant
  std::uint64_t skipped = 0;     ///< not rendered: too far behind real time to be sent
  double max_lag_ms = 0.0;       ///< the most a frame was ready after its due time (0: never)
  double render_ms_total = 0.0;  ///< wall time in frameFor
  double render_ms_max = 0.0;
  std::uint64_t preroll_frames = 0;  ///< rendered before the start instant was set
  std::size_t ring_capacity = 0, ring_max_occupancy = 0;
  std::string error;             ///< the producer threw: its message (the ring was finished)
};

/// The render thread: frames from a producer (made on that thread by `make`) into a FrameRing.
class RenderAhead {
 public:
  using Factory = std::function<std::unique_ptr<FrameProducer>()>;
  explicit RenderAhead(RenderAheadOptions options = {});
  ~RenderAhead();  ///< stops and joins
  RenderAhead(const RenderAhead&) = delete;
  RenderAhead& operator=(const RenderAhead&) = delete;

  /// Starts the thread: it renders until the ring is full (the pre-roll), then keeps it full.
  void start(Factory make);
  /// The start instant on CLOCK_MONOTONIC (frame due times are relative to it): from now on a
  /// frame that is not ready in time counts as late or is skipped.
  void setStart(TimeNs start_ns);
  /// The ring the camera consumes (shared: it outlives whichever side ends first).
  std::shared_ptr<FrameRing> ring() const { return ring_; }
  void stop();
  void join();
  bool finished() const { return finished_.load(); }
  RenderAheadStats stats() const;

 private:
  void run(const Factory& make);

  RenderAheadOptions options_;
  std::shared_ptr<FrameRing> ring_;
  std::thread thread_;
  std::atomic<TimeNs> start_ns_{-1};
  std::atomic<bool> stop_{false}, finished_{false};
  mutable std::mutex m_;
  RenderAheadStats stats_;
};

}  // namespace tamar::hil
