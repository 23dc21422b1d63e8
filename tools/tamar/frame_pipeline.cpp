#include "frame_pipeline.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <stdexcept>

#include "scenario_setup.hpp"

namespace tamar::tools {

void FrameProducer::Options::validate() const {
  if (max_ahead < 1) throw std::invalid_argument("FrameProducer: max_ahead must be >= 1");
}

FrameProducer::FrameProducer(RendererFactory make_renderer, FrameCache* cache, Options options)
    : make_renderer_(std::move(make_renderer)), cache_(cache), options_(options) {
  options_.validate();
  if (!make_renderer_) throw std::invalid_argument("FrameProducer: a renderer factory is needed");
  if (options_.threaded) thread_ = std::thread([this] { renderLoop(); });
}

FrameProducer::~FrameProducer() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void FrameProducer::submit(const sim::CameraEvent& event) {
  if (full()) throw std::logic_error("FrameProducer::submit: the queue is full");
  Job job{submitted_++, event};
  {
    std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  cv_.notify_all();
}

ProducedFrame FrameProducer::take() {
  if (taken_ == submitted_) throw std::logic_error("FrameProducer::take: no frame was submitted");
  ++taken_;
  if (!options_.threaded) {
    Job job = std::move(jobs_.front());
    jobs_.pop_front();
    return produce(job);
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_);
  cv_.wait(lock, [&] { return !done_.empty() || error_; });
  wait_ms_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (done_.empty()) std::rethrow_exception(error_);
  ProducedFrame f = std::move(done_.front());
  done_.pop_front();
  return f;
}

FrameProducerStats FrameProducer::stats() const {
  std::lock_guard lock(mutex_);
  FrameProducerStats s = counts_;
  s.wait_ms = wait_ms_;
  return s;
}

void FrameProducer::renderLoop() {
  // Frames go to the renderer with submit() and come back, finished, from take(), in order: the
  // renderer draws the next one while its worker warps and exposes the last (and, with draw
  // threads, draws several at once). `flight` holds the jobs submitted and not yet taken.
  struct InFlight {
    Job job;
    bool catch_up;
  };
  std::deque<InFlight> flight;
  auto collect = [&] {
    InFlight f = std::move(flight.front());
    flight.pop_front();
    const scenes::RenderedFrame img = renderer_->take();
    if (f.catch_up) return;  // rendered only to bring the renderer's state up to a miss
    ProducedFrame out;
    out.frame = cameraFrameOf(img, f.job.event, &out.render_ms, options_.labels ? &out.labels : nullptr);
    const sim::CameraEvent& e = f.job.event;
    if (cache_) cache_->put(f.job.index, CachedFrame{FrameView{e.t_ns, e.frame_id, e.exposure_s, e.T_world_cam}, out.frame.image, out.labels});
    std::lock_guard lock(mutex_);
    ++counts_.rendered;
    done_.push_back(std::move(out));
    cv_.notify_all();
  };
  auto send = [&](const Job& job, bool catch_up) {
    renderer_->submit(job.event.T_world_cam, nsToSeconds(job.event.t_ns));
    flight.push_back(InFlight{job, catch_up});
    if (catch_up) {
      std::lock_guard lock(mutex_);
      ++counts_.catch_up;
    }
    if (flight.size() >= kRenderDepth) collect();
  };
  try {
    for (;;) {
      Job job;
      bool have = false;
      {
        std::unique_lock lock(mutex_);
        if (flight.empty()) cv_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
        if (stop_) break;
        if (!jobs_.empty()) {
          job = std::move(jobs_.front());
          jobs_.pop_front();
          have = true;
        }
      }
      if (!have) {  // nothing more submitted yet: finish the frames in hand
        collect();
        continue;
      }
      const std::size_t i = job.index;
      history_.push_back(job.event);  // history_[i]: jobs come in index order
      if (auto cached = fromCache(job)) {
        while (!flight.empty()) collect();  // frames leave in order
        std::lock_guard lock(mutex_);
        done_.push_back(std::move(*cached));
        cv_.notify_all();
        continue;
      }
      if (!renderer_) renderer_ = make_renderer_();
      if (rendered_up_to_ < i) {
        // The renderer follows frames in time order (motion blur, auto exposure): render the
        // frames the cache gave since, so that this one comes out as in a run without the cache.
        spdlog::info("frame cache: frame {} is missing; rendering frames {}..{} again to reach it", i, rendered_up_to_, i - 1);
        for (std::size_t j = rendered_up_to_; j < i; ++j) send(Job{j, history_[j]}, true);
      }
      send(job, false);
      rendered_up_to_ = i + 1;
    }
  } catch (...) {
    std::lock_guard lock(mutex_);
    error_ = std::current_exception();
  }
  cv_.notify_all();
  renderer_.reset();  // VTK and its OSMesa context end in the thread that made them
}

std::optional<ProducedFrame> FrameProducer::fromCache(const Job& job) {
  if (!cache_) return std::nullopt;
  const sim::CameraEvent& e = job.event;
  auto c = cache_->get(job.index, FrameView{e.t_ns, e.frame_id, e.exposure_s, e.T_world_cam}, options_.labels);
  if (!c) return std::nullopt;
  ProducedFrame out;
  out.frame.t_ns = e.t_ns;
  out.frame.frame_id = e.frame_id;
  out.frame.exposure_s = e.exposure_s;
  out.frame.image = std::move(c->grey);
  out.labels = std::move(c->labels);
  out.cached = true;
  std::lock_guard lock(mutex_);
  ++counts_.cached;
  return out;
}

ProducedFrame FrameProducer::produce(const Job& job) {
  const std::size_t i = job.index;
  history_.push_back(job.event);  // history_[i]: jobs come in index order
  const sim::CameraEvent& e = job.event;
  const FrameView view{e.t_ns, e.frame_id, e.exposure_s, e.T_world_cam};
  if (auto cached = fromCache(job)) return std::move(*cached);
  ProducedFrame out;
  if (!renderer_) renderer_ = make_renderer_();
  if (rendered_up_to_ < i) {
    // The renderer follows frames in time order (motion blur, auto exposure): render the frames
    // the cache gave since, so that this one comes out as in a run without the cache.
    spdlog::info("frame cache: frame {} is missing; rendering frames {}..{} again to reach it", i, rendered_up_to_, i - 1);
    for (std::size_t j = rendered_up_to_; j < i; ++j) {
      renderCameraFrame(*renderer_, history_[j]);
      std::lock_guard lock(mutex_);
      ++counts_.catch_up;
    }
  }
  out.frame = renderCameraFrame(*renderer_, e, &out.render_ms, options_.labels ? &out.labels : nullptr);
  rendered_up_to_ = i + 1;
  if (cache_) cache_->put(i, CachedFrame{view, out.frame.image, out.labels});
  std::lock_guard lock(mutex_);
  ++counts_.rendered;
  return out;
}

}  // namespace tamar::tools
