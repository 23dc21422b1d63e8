#include "tamar/hil/render_ahead.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "tamar/hil/sources.hpp"

namespace tamar::hil {

// ---------------------------------------------------------------- FrameRing

FrameRing::FrameRing(std::size_t capacity) : capacity_(capacity) {
  if (capacity_ < 1) throw std::invalid_argument("FrameRing: capacity must be >= 1");
}

bool FrameRing::push(PacedFrame frame) {
  std::unique_lock<std::mutex> lk(m_);
  cv_.wait(lk, [this] { return closed_ || q_.size() < capacity_; });
  if (closed_) return false;
  q_.push_back(std::move(frame));
  ++pushed_;
  max_occupancy_ = std::max(max_occupancy_, q_.size());
  cv_.notify_all();
  return true;
}

void FrameRing::finish() {
  std::lock_guard<std::mutex> lk(m_);
  finished_ = true;
  cv_.notify_all();
}

void FrameRing::close() {
  std::lock_guard<std::mutex> lk(m_);
  closed_ = true;
  q_.clear();
  cv_.notify_all();
}

std::optional<TimeNs> FrameRing::frontDue() const {
  std::lock_guard<std::mutex> lk(m_);
  if (q_.empty()) return std::nullopt;
  return q_.front().due_ns;
}

bool FrameRing::pop(PacedFrame& out) {
  std::lock_guard<std::mutex> lk(m_);
  if (q_.empty()) return false;
  out = std::move(q_.front());
  q_.pop_front();
  cv_.notify_all();
  return true;
}

bool FrameRing::ended() const {
  std::lock_guard<std::mutex> lk(m_);
  return (finished_ || closed_) && q_.empty();
}

void FrameRing::waitFullOrFinished(TimeNs until_ns) const {
  std::unique_lock<std::mutex> lk(m_);
  const TimeNs left = until_ns - monotonicNowNs();
  if (left <= 0) return;
  cv_.wait_for(lk, std::chrono::nanoseconds(left), [this] { return finished_ || closed_ || q_.size() >= capacity_; });
}

std::size_t FrameRing::size() const {
  std::lock_guard<std::mutex> lk(m_);
  return q_.size();
}

std::size_t FrameRing::maxOccupancy() const {
  std::lock_guard<std::mutex> lk(m_);
  return max_occupancy_;
}

std::uint64_t FrameRing::pushed() const {
  std::lock_guard<std::mutex> lk(m_);
  return pushed_;
}

bool FrameRing::finished() const {
  std::lock_guard<std::mutex> lk(m_);
  return finished_;
}

// ---------------------------------------------------------------- RenderAhead

void RenderAheadOptions::validate() const {
  if (ring_frames < 1 || ring_frames > 100000)
    throw std::invalid_argument("RenderAheadOptions.ring_frames: must be in [1, 100000]");
  if (lead_ms < 0 || lead_ms > 1000) throw std::invalid_argument("RenderAheadOptions.lead_ms: must be in [0, 1000]");
  if (first_lead_ms < lead_ms || first_lead_ms > 1000)
    throw std::invalid_argument("RenderAheadOptions.first_lead_ms: must be in [lead_ms, 1000]");
  if (max_lag_ms < 0 || max_lag_ms > 60000) throw std::invalid_argument("RenderAheadOptions.max_lag_ms: must be in [0, 60000]");
}

RenderAhead::RenderAhead(RenderAheadOptions options) : options_(options) {
  options_.validate();
  ring_ = std::make_shared<FrameRing>(options_.ring_frames);
}

RenderAhead::~RenderAhead() {
  stop();
  join();
}

void RenderAhead::start(Factory make) {
  if (thread_.joinable()) throw std::logic_error("RenderAhead::start: already running");
  stop_ = false;
  finished_ = false;
  thread_ = std::thread([this, make = std::move(make)]() { run(make); });
}

void RenderAhead::setStart(TimeNs start_ns) { start_ns_ = start_ns; }

void RenderAhead::stop() {
  stop_ = true;
  ring_->close();
}

void RenderAhead::join() {
  if (thread_.joinable()) thread_.join();
}

RenderAheadStats RenderAhead::stats() const {
  std::lock_guard<std::mutex> lk(m_);
  RenderAheadStats s = stats_;
  s.ring_capacity = ring_->capacity();
  s.ring_max_occupancy = ring_->maxOccupancy();
  return s;
}

void RenderAhead::run(const Factory& make) {
  try {
    std::unique_ptr<FrameProducer> producer = make();  // created, used and destroyed here only
    std::uint64_t index = 0;
    double expected_ms = 0.0;  // the last frame's render time: what the next one will likely take
    while (!stop_.load()) {
      const auto ev = producer->nextEvent();
      if (!ev) break;
      const TimeNs due_ns = ev->t_ns;
      const TimeNs lead_ns = static_cast<TimeNs>(index == 0 ? options_.first_lead_ms : options_.lead_ms) * 1'000'000;
      ++index;
      {
        std::lock_guard<std::mutex> lk(m_);
        ++stats_.events;
      }
      const TimeNs start = start_ns_.load();
      if (start >= 0 && monotonicNowNs() + static_cast<TimeNs>(expected_ms * 1e6) >
                            start + due_ns + static_cast<TimeNs>(options_.max_lag_ms) * 1'000'000) {
        std::lock_guard<std::mutex> lk(m_);
        ++stats_.skipped;
        continue;
      }
      const TimeNs r0 = monotonicNowNs();
      PacedFrame p{due_ns, producer->frameFor(*ev)};
      const TimeNs r1 = monotonicNowNs();
      expected_ms = static_cast<double>(r1 - r0) * 1e-6;
      {
        std::lock_guard<std::mutex> lk(m_);
        stats_.render_ms_total += expected_ms;
        stats_.render_ms_max = std::max(stats_.render_ms_max, expected_ms);
        const TimeNs s = start_ns_.load();
        if (s < 0) {
          ++stats_.preroll_frames;
        } else if (r1 > s + due_ns - lead_ns) {
          ++stats_.late;
          stats_.max_lag_ms = std::max(stats_.max_lag_ms, static_cast<double>(r1 - (s + due_ns)) * 1e-6);
        }
      }
      if (!ring_->push(std::move(p))) break;  // the consumer closed the ring
      std::lock_guard<std::mutex> lk(m_);
      ++stats_.rendered;
    }
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lk(m_);
    stats_.error = e.what();
  }
  ring_->finish();
  finished_ = true;
}

}  // namespace tamar::hil
