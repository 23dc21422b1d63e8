#include "tamar/hil/dispatcher.hpp"

#include <algorithm>
#include <chrono>
#include <climits>

namespace tamar::hil {

EventDispatcher::EventDispatcher(const std::vector<Odometry*>& estimators, Recorder* recorder, const Options& options)
    : recorder_(recorder), record_frames_(options.record_frames) {
  for (Odometry* o : estimators) feeds_.push_back({o, {}, {}, {}});
  if (options.origin) {
    plane_.emplace(*options.origin);
    if (recorder_) recorder_->setWorldOrigin(*options.origin);
  }
}

void EventDispatcher::imu(const ImuSample& s, TimeNs arrival_ns) {
  if (recorder_) recorder_->writeImu(s, arrival_ns);
  for (auto& f : feeds_) f.odometry->addImu(s);
  ++imu_;
}

void EventDispatcher::gps(const GpsFix& f, TimeNs arrival_ns) {
  if (recorder_) recorder_->writeGps(f, arrival_ns);
  const wire::GeodeticPoint at{f.latitude_deg, f.longitude_deg, f.altitude_m};
  if (!plane_ && f.fix_valid) {
    plane_.emplace(at);
    if (recorder_) recorder_->setWorldOrigin(at);
  }
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  if (plane_) p = plane_->toEnu(at);
  if (f.fix_valid && plane_) gps_track_world_.emplace_back(f.t_ns, p);
  feedGps(f, p);
}

void EventDispatcher::gps(const GpsFix& f, const Eigen::Vector3d& p_gps_in_world_m, TimeNs arrival_ns) {
  if (recorder_) recorder_->writeGps(f, arrival_ns);
  feedGps(f, p_gps_in_world_m);
}

void EventDispatcher::feedGps(const GpsFix& f, const Eigen::Vector3d& p_gps_in_world_m) {
  for (auto& e : feeds_) e.odometry->addGps(f, p_gps_in_world_m);
  ++gps_;
}

void EventDispatcher::frame(const CameraFrame& f, TimeNs arrival_ns) {
  if (recorder_ && record_frames_) recorder_->writeFrame(f, arrival_ns);
  for (auto& e : feeds_) {
    const auto t0 = std::chrono::steady_clock::now();
    PoseEstimate pose = e.odometry->addFrame(f);
    // Its own time, and that of work another estimator did for it (shared tracks): its cost alone.
    e.frame_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() +
                         e.odometry->reusedWorkMs());
    ++e.status_counts[std::string(toString(pose.status))];
    e.poses.push_back(std::move(pose));
  }
  ++frames_;
}

void dispatch(EventDispatcher& d, const ArrivedMessage& m) {
  if (const auto* f = std::get_if<CameraFrame>(&m.msg)) d.frame(*f, m.arrival_ns);
  else if (const auto* i = std::get_if<ImuSample>(&m.msg)) d.imu(*i, m.arrival_ns);
  else d.gps(std::get<GpsFix>(m.msg), m.arrival_ns);
}

ReorderBuffer::ReorderBuffer(const Options& options)
    : options_(options),
      window_ns_(static_cast<TimeNs>(options.window_ms) * 1'000'000),
      gps_latency_ns_(static_cast<TimeNs>(options.gps_latency_ms * 1e6)),
      gps_allowance_ns_(static_cast<TimeNs>(options.gps_transport_allowance_ms) * 1'000'000) {}

void ReorderBuffer::accept(ArrivedMessage a) {
  TimeNs key = a.arrival_ns;
  int rank = 1;
  if (const auto* g = std::get_if<GpsFix>(&a.msg); g && options_.gps_latency_ms >= 0) key = g->t_ns + gps_latency_ns_;
  if (const auto* f = std::get_if<CameraFrame>(&a.msg)) {
    key = f->t_ns;
    rank = 2;
    last_key_[kCamera] = std::max(last_key_[kCamera], key);
    last_seen_[kCamera] = a.arrival_ns;
  } else if (const auto* i = std::get_if<ImuSample>(&a.msg)) {
    key = i->t_ns;
    rank = 0;
    last_key_[kImu] = std::max(last_key_[kImu], key);
    last_seen_[kImu] = a.arrival_ns;
  }
  if (first_arrival_ == INT64_MIN) first_arrival_ = a.arrival_ns;
  buffer_.push_back({key, rank, seq_++, std::move(a)});
}

TimeNs ReorderBuffer::watermark(TimeNs now, const Ended& ended) const {
  TimeNs w = now;
  if (options_.gps_present && options_.gps_latency_ms >= 0 && !ended.gps) w = now - gps_allowance_ns_;
  const bool live[2] = {options_.camera_present && !ended.camera, options_.imu_present && !ended.imu};
  for (int s = 0; s < 2; ++s) {
    if (!live[s]) continue;
    // A stream silent for the window (or never heard from within it) is not waited for.
    const TimeNs seen = last_seen_[s] != INT64_MIN ? last_seen_[s] : first_arrival_;
    if (seen == INT64_MIN || now - seen > window_ns_) continue;
    w = std::min(w, last_key_[s]);
  }
  return w;
}

void ReorderBuffer::release(EventDispatcher& d, TimeNs now, const Ended& ended, bool all) {
  if (buffer_.empty()) return;
  if (window_ns_ == 0) {  // plain arrival order
    for (const auto& p : buffer_) dispatch(d, p.a);
    buffer_.clear();
    return;
  }
  const TimeNs mark = watermark(now, ended);
  std::stable_sort(buffer_.begin(), buffer_.end(), [](const Pending& x, const Pending& y) {
    return x.key != y.key ? x.key < y.key : x.rank != y.rank ? x.rank < y.rank : x.seq < y.seq;
  });
  std::size_t n = 0;
  for (; n < buffer_.size(); ++n) {
    const Pending& p = buffer_[n];
    const bool old = now - p.a.arrival_ns > window_ns_;
    if (!all && p.key > mark && !old) break;
    if (!all && p.key > mark) ++stats_.released_by_window;
    if (p.key < last_dispatched_key_) ++stats_.out_of_order;  // arrived after a later one was handed over
    last_dispatched_key_ = std::max(last_dispatched_key_, p.key);
    stats_.max_wait_ms = std::max(stats_.max_wait_ms, static_cast<double>(now - p.a.arrival_ns) * 1e-6);
    if (p.seq != dispatched_seq_) ++stats_.reordered;
    dispatched_seq_ = p.seq + 1;
    dispatch(d, p.a);
  }
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(n));
}

}  // namespace tamar::hil
