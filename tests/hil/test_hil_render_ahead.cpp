// Render ahead (`tamar emit all`): frames from a producer thread into a bounded ring, taken out by
// a paced consumer. The ring never holds more than its capacity whatever the route's length; a
// producer slower than real time is counted (late frames, lag, skipped frames), never silent; the
// producer lives on the render thread only. Synthetic producers (small images, sleeps for the
// render time): no renderer, no camera, no network.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include "tamar/hil/render_ahead.hpp"
#include "tamar/hil/sources.hpp"

namespace {

using namespace tamar;
using namespace tamar::hil;

/// `n` events every `period_ms`; each frame takes `render_ms` to make. Records the thread it was
/// created on and every thread it is used on.
class SleepyProducer : public FrameProducer {
 public:
  SleepyProducer(int n, int period_ms, int render_ms, std::atomic<bool>* wrong_thread)
      : n_(n), period_ms_(period_ms), render_ms_(render_ms), owner_(std::this_thread::get_id()), wrong_(wrong_thread) {}
  ~SleepyProducer() override { check(); }
  std::optional<FrameRequest> nextEvent() override {
    check();
    if (i_ >= n_) return std::nullopt;
    FrameRequest e;
    e.t_ns = static_cast<TimeNs>(i_) * period_ms_ * 1'000'000;
    e.frame_id = static_cast<std::uint64_t>(i_);
    ++i_;
    return e;
  }
  CameraFrame frameFor(const FrameRequest& e) override {
    check();
    if (render_ms_ > 0) std::this_thread::sleep_for(std::chrono::milliseconds(render_ms_));
    CameraFrame f;
    f.t_ns = e.t_ns;
    f.frame_id = e.frame_id;
    f.image = cv::Mat(4, 4, CV_8UC1, cv::Scalar(static_cast<double>(e.frame_id % 256)));
    return f;
  }

 private:
  void check() const {
    if (std::this_thread::get_id() != owner_) *wrong_ = true;
  }
  int n_, period_ms_, render_ms_, i_ = 0;
  std::thread::id owner_;
  std::atomic<bool>* wrong_;
};

/// Pops each frame when it is due (like the camera), recording the most frames ever queued.
struct PacedConsumer {
  std::uint64_t taken = 0;
  std::uint64_t out_of_order = 0;
  void run(FrameRing& ring, TimeNs start_ns, double timeout_s) {
    const TimeNs give_up = monotonicNowNs() + secondsToNs(timeout_s);
    TimeNs last_due = -1;
    while (!ring.ended() && monotonicNowNs() < give_up) {
      if (const auto due = ring.frontDue(); due && monotonicNowNs() >= start_ns + *due) {
        PacedFrame f;
        ASSERT_TRUE(ring.pop(f));
        if (f.due_ns <= last_due) ++out_of_order;
        last_due = f.due_ns;
        ++taken;
        continue;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
};

TEST(HilFrameRing, BlocksTheProducerWhenFullAndEndsAfterFinish) {
  FrameRing ring(2);
  std::atomic<int> pushed{0};
  std::thread producer([&] {
    for (int i = 0; i < 5; ++i) {
      if (!ring.push(PacedFrame{i, CameraFrame{}})) break;
      ++pushed;
    }
    ring.finish();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(pushed.load(), 2);  // full: the third push waits
  EXPECT_FALSE(ring.ended());
  PacedFrame f;
  int popped = 0;
  const TimeNs give_up = monotonicNowNs() + secondsToNs(5.0);
  while (!ring.ended() && monotonicNowNs() < give_up) {
    if (ring.pop(f)) {
      EXPECT_EQ(f.due_ns, popped);
      ++popped;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  producer.join();
  EXPECT_EQ(popped, 5);
  EXPECT_TRUE(ring.ended());
  EXPECT_LE(ring.maxOccupancy(), 2U);
  EXPECT_EQ(ring.pushed(), 5U);
}

TEST(HilFrameRing, CloseReleasesABlockedProducer) {
  FrameRing ring(1);
  ASSERT_TRUE(ring.push(PacedFrame{}));
  std::atomic<bool> returned{false}, result{true};
  std::thread producer([&] {
    result = ring.push(PacedFrame{});
    returned = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(returned.load());
  ring.close();
  producer.join();
  EXPECT_FALSE(result.load());
  EXPECT_TRUE(ring.ended());
  EXPECT_THROW(FrameRing(0), std::invalid_argument);
}

// A fast producer over a route far longer than the ring: occupancy stays at the capacity, every
// frame is delivered in order, none late or skipped, and the producer never left its thread.
TEST(HilRenderAhead, ShortRouteSmallRingStaysBoundedAndOnTime) {
  std::atomic<bool> wrong_thread{false};
  RenderAheadOptions o;
  o.ring_frames = 4;
  o.lead_ms = 0;
  o.first_lead_ms = 0;
  RenderAhead ra(o);
  ra.start([&] { return std::make_unique<SleepyProducer>(60, 10, 0, &wrong_thread); });
  auto ring = ra.ring();
  ring->waitFullOrFinished(monotonicNowNs() + secondsToNs(5.0));
  EXPECT_EQ(ring->size(), 4U);  // the pre-roll filled the ring and stopped there
  const TimeNs start = monotonicNowNs() + 50'000'000;
  ra.setStart(start);
  PacedConsumer c;
  c.run(*ring, start, 10.0);
  ra.join();
  const auto s = ra.stats();
  EXPECT_EQ(c.taken, 60U);
  EXPECT_EQ(c.out_of_order, 0U);
  EXPECT_EQ(s.events, 60U);
  EXPECT_EQ(s.rendered, 60U);
  EXPECT_GE(s.preroll_frames, 4U);  // the ring's 4, and perhaps the one waiting to go in
  EXPECT_LE(s.preroll_frames, 5U);
  EXPECT_EQ(s.ring_capacity, 4U);
  EXPECT_LE(s.ring_max_occupancy, 4U);
  EXPECT_EQ(s.late, 0U);
  EXPECT_EQ(s.skipped, 0U);
  EXPECT_EQ(s.max_lag_ms, 0.0);
  EXPECT_TRUE(s.error.empty()) << s.error;
  // The consumer ended on time: the last frame is due at 590 ms.
  EXPECT_LT(nsToSeconds(monotonicNowNs() - start), 0.59 + 1.0);
  EXPECT_FALSE(wrong_thread.load());
}

// A producer slower than real time (40 ms a frame for 20 ms periods): frames come late, with a
// measured lag, and those that could no longer be sent within max_lag_ms are skipped; every
// event is either rendered or skipped, and the route still ends on time.
TEST(HilRenderAhead, SlowProducerCountsLateAndSkippedFrames) {
  std::atomic<bool> wrong_thread{false};
  RenderAheadOptions o;
  o.ring_frames = 2;
  o.lead_ms = 0;
  o.first_lead_ms = 0;
  o.max_lag_ms = 100;
  RenderAhead ra(o);
  ra.start([&] { return std::make_unique<SleepyProducer>(50, 20, 40, &wrong_thread); });
  auto ring = ra.ring();
  ring->waitFullOrFinished(monotonicNowNs() + secondsToNs(5.0));
  const TimeNs start = monotonicNowNs();
  ra.setStart(start);
  PacedConsumer c;
  c.run(*ring, start, 10.0);
  ra.join();
  const auto s = ra.stats();
  EXPECT_EQ(s.events, 50U);
  EXPECT_EQ(s.rendered + s.skipped, s.events);
  EXPECT_EQ(c.taken, s.rendered);
  EXPECT_GT(s.late, 0U);
  EXPECT_GT(s.skipped, 0U);
  EXPECT_GT(s.max_lag_ms, 0.0);
  // Skipping keeps the lag near max_lag_ms: it never drifts with the route's length (0.5 s
  // behind by the end without skipping). Loose bound: a loaded machine sleeps long.
  EXPECT_LT(s.max_lag_ms, 100.0 + 40.0 + 250.0);
  EXPECT_LE(s.ring_max_occupancy, 2U);
  // 50 frames of 20 ms: the last one is due at 0.98 s; the route ends close to it.
  EXPECT_LT(nsToSeconds(monotonicNowNs() - start), 0.98 + 0.1 + 1.0);
  EXPECT_FALSE(wrong_thread.load());
}

// Nobody consumes: stop() releases the render thread blocked on the full ring at once.
TEST(HilRenderAhead, StopReleasesAProducerBlockedOnAFullRing) {
  std::atomic<bool> wrong_thread{false};
  RenderAheadOptions o;
  o.ring_frames = 3;
  RenderAhead ra(o);
  ra.start([&] { return std::make_unique<SleepyProducer>(1000, 10, 0, &wrong_thread); });
  ra.ring()->waitFullOrFinished(monotonicNowNs() + secondsToNs(5.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(ra.ring()->size(), 3U);
  const TimeNs t = monotonicNowNs();
  ra.stop();
  ra.join();
  EXPECT_LT(nsToSeconds(monotonicNowNs() - t), 1.0);
  EXPECT_TRUE(ra.finished());
  EXPECT_EQ(ra.stats().rendered, 3U);
  EXPECT_FALSE(wrong_thread.load());
}

TEST(HilRenderAhead, ProducerErrorsEndTheRingWithTheMessage) {
  struct Failing : FrameProducer {
    std::optional<FrameRequest> nextEvent() override { return FrameRequest{}; }
    CameraFrame frameFor(const FrameRequest&) override { throw std::runtime_error("no GL context"); }
  };
  RenderAhead ra;
  ra.start([] { return std::make_unique<Failing>(); });
  ra.join();
  EXPECT_TRUE(ra.ring()->ended());
  EXPECT_EQ(ra.stats().error, "no GL context");
  RenderAheadOptions bad;
  bad.ring_frames = 0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

}  // namespace
