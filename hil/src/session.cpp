#include "tamar/hil/session.hpp"

#include <cstdio>
#include <memory>
#include <mutex>
#include <condition_variable>
#include <deque>
#include <stdexcept>
#include <thread>
#include <variant>
#include <functional>
#include <climits>

namespace tamar::hil {

void SessionOptions::validate() const {
  if (duration_s < 0) throw std::invalid_argument("SessionOptions.duration_s: must be >= 0");
  if (idle_timeout_ms <= 0) throw std::invalid_argument("SessionOptions.idle_timeout_ms: must be > 0");
  if (reorder_window_ms < 0 || reorder_window_ms > 10000)
    throw std::invalid_argument("SessionOptions.reorder_window_ms: must be in [0, 10000]");
  if (!(gps_latency_ms < 10000.0)) throw std::invalid_argument("SessionOptions.gps_latency_ms: must be < 10000");
  if (gps_transport_allowance_ms < 0 || gps_transport_allowance_ms > reorder_window_ms)
    throw std::invalid_argument("SessionOptions.gps_transport_allowance_ms: must be in [0, reorder_window_ms]");
  if (origin) origin->validate();
}

namespace {

template <class Src>
void collectCounters(SessionResult& r, const char* name, Src* s) {
  if (s) r.counters.emplace_back(std::string(name) + " " + s->describe(), s->counters());
}

EventDispatcher::Options dispatcherOptions(const SessionOptions& o) {
  EventDispatcher::Options d;
  d.origin = o.origin;
  return d;
}

/// The dispatcher's counts and feeds into the result; the sources' counters; the recorder closed.
void finishSession(SessionResult& r, EventDispatcher& d, CameraSource* camera, ImuSource* imu, GpsSource* gps,
                   Recorder* recorder) {
  r.imu = d.imuCount();
  r.gps = d.gpsCount();
  r.frames = d.frameCount();
  r.gps_track_world = d.gpsTrackWorld();
  r.estimators = d.takeFeeds();
  if (!r.estimators.empty()) r.poses = r.estimators.front().poses;
  collectCounters(r, "camera", camera);
  collectCounters(r, "imu", imu);
  collectCounters(r, "gps", gps);
  if (recorder) recorder->finish(r.counters);
}

/// The next message of each log source, read ahead one at a time.
struct ReplayHeads {
  CameraSource* camera;
  ImuSource* imu;
  GpsSource* gps;
  std::optional<CameraFrame> cf;
  std::optional<ImuSample> is;
  std::optional<GpsFix> gf;

  template <class Src, class T>
  static void pull(Src* src, std::optional<T>& slot) {
    if (!src || slot) return;
    T v;
    if (src->next(v, 1000) == ReadStatus::kOk) slot = std::move(v);
  }
  void pullAll() {
    pull(camera, cf);
    pull(imu, is);
    pull(gps, gf);
  }
  /// Dispatches the head of `stream` when its stamp is `t_ns`; false when it is not.
  bool dispatchIf(EventDispatcher& d, StreamKind stream, TimeNs t_ns) {
    switch (stream) {
      case StreamKind::kImu:
        pull(imu, is);
        if (!is || is->t_ns != t_ns) return false;
        d.imu(*is);
        is.reset();
        return true;
      case StreamKind::kGps:
        pull(gps, gf);
        if (!gf || gf->t_ns != t_ns) return false;
        d.gps(*gf);
        gf.reset();
        return true;
      case StreamKind::kCamera:
        pull(camera, cf);
        if (!cf || cf->t_ns != t_ns) return false;
        d.frame(*cf);
        cf.reset();
        return true;
    }
    return false;
  }
  /// Dispatches the head with the smallest stamp (ties: IMU, GPS, then the frame, which sees
  /// both); false when every source has ended.
  bool dispatchEarliest(EventDispatcher& d) {
    pullAll();
    if (!cf && !is && !gf) return false;
    const TimeNs tc = cf ? cf->t_ns : INT64_MAX, ti = is ? is->t_ns : INT64_MAX, tg = gf ? gf->t_ns : INT64_MAX;
    if (is && ti <= tg && ti <= tc) {
      d.imu(*is);
      is.reset();
    } else if (gf && tg <= tc) {
      d.gps(*gf);
      gf.reset();
    } else {
      d.frame(*cf);
      cf.reset();
    }
    return true;
  }
};

/// The recorded order first: each row names the stream whose next message comes now. A row that
/// does not match is reported and ends it.
void replayRecordedOrder(ReplayHeads& heads, EventDispatcher& d, const std::vector<ArrivalRow>& order, SessionResult& r) {
  for (std::size_t row = 0; row < order.size(); ++row) {
    const ArrivalRow& a = order[row];
    if (!heads.dispatchIf(d, a.stream, a.t_ns)) {
      r.warnings.push_back("arrival order row " + std::to_string(row + 1) + " (" + toString(a.stream) + " t_ns " +
                           std::to_string(a.t_ns) + ") does not match the log's next " + toString(a.stream) +
                           " message: the rest is merged by timestamp");
      break;
    }
    ++r.replayed_in_recorded_order;
  }
}

}  // namespace

SessionResult runReplay(CameraSource* camera, ImuSource* imu, GpsSource* gps, const std::vector<Odometry*>& estimators,
                        Recorder* recorder, const SessionOptions& options) {
  options.validate();
  SessionResult r;
  EventDispatcher d(estimators, recorder, dispatcherOptions(options));
  ReplayHeads heads{camera, imu, gps, {}, {}, {}};
  replayRecordedOrder(heads, d, options.replay_order, r);
  std::uint64_t merged = 0;
  while (heads.dispatchEarliest(d)) ++merged;
  if (!options.replay_order.empty() && merged > 0 && r.replayed_in_recorded_order == options.replay_order.size())
    r.warnings.push_back(std::to_string(merged) + " messages of the log are not in its arrival order: merged by timestamp");
  finishSession(r, d, camera, imu, gps, recorder);
  return r;
}

SessionResult runReplay(CameraSource* camera, ImuSource* imu, GpsSource* gps, Odometry& odometry, Recorder* recorder,
                        const SessionOptions& options) {
  return runReplay(camera, imu, gps, std::vector<Odometry*>{&odometry}, recorder, options);
}

namespace {

/// One reader thread per live source: each queues what it reads with its arrival time, reports
/// a source silent for idle_timeout_ms (and stops it) and marks its stream ended.
class LiveReaders {
 public:
  LiveReaders(const SessionOptions& options) : idle_timeout_ms_(options.idle_timeout_ms) {}
  ~LiveReaders() { stopAndJoin(); }

  void start(CameraSource* camera, ImuSource* imu, GpsSource* gps) {
    ended_.camera = camera == nullptr;
    ended_.imu = imu == nullptr;
    ended_.gps = gps == nullptr;
    startReader<CameraFrame>(camera, "camera", camera_done_);
    startReader<ImuSample>(imu, "imu", imu_done_);
    startReader<GpsFix>(gps, "gps", gps_done_);
  }
  /// Waits up to 100 ms for messages; returns what arrived (empty when none did).
  std::deque<ArrivedMessage> wait() {
    std::deque<ArrivedMessage> batch;
    std::unique_lock<std::mutex> lk(m_);
    cv_.wait_for(lk, std::chrono::milliseconds(100), [&] { return !queue_.empty() || running_.load() == 0; });
    batch.swap(queue_);
    return batch;
  }
  bool anyRunning() const { return running_.load() != 0; }
  ReorderBuffer::Ended ended() const {
    return {ended_.camera || camera_done_.load(), ended_.imu || imu_done_.load(), ended_.gps || gps_done_.load()};
  }
  void requestStop() { quit_ = true; }
  void stopAndJoin() {
    quit_ = true;
    for (auto& t : threads_) t.join();
    threads_.clear();
  }
  std::vector<std::string> warnings() {
    std::lock_guard<std::mutex> lk(m_);
    return warnings_;
  }

 private:
  template <class T, class Src>
  void startReader(Src* src, const char* name, std::atomic<bool>& done) {
    if (!src) return;
    ++running_;
    threads_.emplace_back([this, src, name, &done] {
      read<T>(*src, name);
      done = true;
      --running_;
      cv_.notify_one();
    });
  }
  template <class T, class Src>
  void read(Src& src, const char* name) {
    TimeNs last_ok = monotonicNowNs();
    while (!quit_.load()) {
      T v;
      ReadStatus st;
      try {
        st = src.next(v, 200);
      } catch (const std::exception& e) {
        warn(std::string(name) + ": " + e.what());
        return;
      }
      if (st == ReadStatus::kEnd) return;
      if (st == ReadStatus::kTimeout) {
        if (monotonicNowNs() - last_ok > static_cast<TimeNs>(idle_timeout_ms_) * 1'000'000) {
          warn(std::string(name) + " silent for " + std::to_string(idle_timeout_ms_) + " ms");
          return;
        }
        continue;
      }
      last_ok = monotonicNowNs();
      {
        std::lock_guard<std::mutex> lk(m_);
        queue_.push_back({SensorMessage(std::move(v)), last_ok});
      }
      cv_.notify_one();
    }
  }
  void warn(std::string w) {
    std::lock_guard<std::mutex> lk(m_);
    warnings_.push_back(std::move(w));
  }

  int idle_timeout_ms_;
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<ArrivedMessage> queue_;
  std::atomic<bool> quit_{false};
  std::atomic<int> running_{0};
  std::atomic<bool> imu_done_{false}, camera_done_{false}, gps_done_{false};
  ReorderBuffer::Ended ended_;
  std::vector<std::string> warnings_;
  std::vector<std::thread> threads_;
};

ReorderBuffer::Options reorderOptions(const SessionOptions& o, CameraSource* camera, ImuSource* imu, GpsSource* gps) {
  ReorderBuffer::Options b;
  b.window_ms = o.reorder_window_ms;
  b.gps_latency_ms = o.gps_latency_ms;
  b.gps_transport_allowance_ms = o.gps_transport_allowance_ms;
  b.camera_present = camera != nullptr;
  b.imu_present = imu != nullptr;
  b.gps_present = gps != nullptr;
  return b;
}

/// The live status line: elapsed time, messages so far, the first estimator's last status.
void printStatusLine(TimeNs elapsed_ns, const EventDispatcher& d) {
  const auto& feeds = d.feeds();
  const std::string st = feeds.empty() || feeds.front().poses.empty()
                             ? std::string("-")
                             : std::string(toString(feeds.front().poses.back().status));
  std::fprintf(stderr, "\r[%6.1f s] imu %llu  gps %llu  frames %llu  status %-12s", nsToSeconds(elapsed_ns),
               static_cast<unsigned long long>(d.imuCount()), static_cast<unsigned long long>(d.gpsCount()),
               static_cast<unsigned long long>(d.frameCount()), st.c_str());
  std::fflush(stderr);
}

}  // namespace

SessionResult runLive(CameraSource* camera, ImuSource* imu, GpsSource* gps, const std::vector<Odometry*>& estimators,
                      Recorder* recorder, const SessionOptions& options, const std::atomic<bool>* stop) {
  options.validate();
  SessionResult r;
  EventDispatcher d(estimators, recorder, dispatcherOptions(options));
  ReorderBuffer buffer(reorderOptions(options, camera, imu, gps));
  LiveReaders readers(options);
  readers.start(camera, imu, gps);
  const TimeNs t0 = monotonicNowNs();
  TimeNs next_status = t0 + kNsPerSecond;
  for (;;) {
    std::deque<ArrivedMessage> batch = readers.wait();
    const bool had_messages = !batch.empty();
    for (auto& a : batch) buffer.accept(std::move(a));
    buffer.release(d, monotonicNowNs(), readers.ended(), false);
    const TimeNs now = monotonicNowNs();
    if (options.status_line && now >= next_status) {
      next_status += kNsPerSecond;
      printStatusLine(now - t0, d);
    }
    const bool timed_out = options.duration_s > 0 && now - t0 >= secondsToNs(options.duration_s);
    if (timed_out || (stop && stop->load())) readers.requestStop();
    if (!had_messages && !readers.anyRunning()) break;
  }
  buffer.release(d, monotonicNowNs(), readers.ended(), true);
  readers.stopAndJoin();
  if (options.status_line) std::fprintf(stderr, "\n");
  r.warnings = readers.warnings();
  const ReorderBuffer::Stats& bs = buffer.stats();
  r.reordered = bs.reordered;
  r.released_by_window = bs.released_by_window;
  r.out_of_order = bs.out_of_order;
  r.max_reorder_wait_ms = bs.max_wait_ms;
  finishSession(r, d, camera, imu, gps, recorder);
  return r;
}

SessionResult runLive(CameraSource* camera, ImuSource* imu, GpsSource* gps, Odometry& odometry, Recorder* recorder,
                      const SessionOptions& options, const std::atomic<bool>* stop) {
  return runLive(camera, imu, gps, std::vector<Odometry*>{&odometry}, recorder, options, stop);
}

}  // namespace tamar::hil
