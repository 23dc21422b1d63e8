#include "tamar/hil/session.hpp"

#include <cstdio>
#include <fstream>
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

/// Hands one message to the estimator and the recorder.
class Dispatcher {
 public:
  Dispatcher(Odometry& odo, Recorder* rec, const SessionOptions& o, SessionResult& r) : odo_(odo), rec_(rec), r_(r) {
    if (o.origin) {
      plane_.emplace(*o.origin);
      if (rec_) rec_->setWorldOrigin(*o.origin);
    }
  }
  void imu(const ImuSample& s, TimeNs arrival_ns = kArrivalUnknown) {
    if (rec_) rec_->writeImu(s, arrival_ns);
    odo_.addImu(s);
    ++r_.imu;
  }
  void gps(const GpsFix& f, TimeNs arrival_ns = kArrivalUnknown) {
    if (rec_) rec_->writeGps(f, arrival_ns);
    if (!plane_ && f.fix_valid) {
      plane_.emplace(wire::GeodeticPoint{f.latitude_deg, f.longitude_deg, f.altitude_m});
      if (rec_) rec_->setWorldOrigin({f.latitude_deg, f.longitude_deg, f.altitude_m});
    }
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    if (plane_) p = plane_->toEnu({f.latitude_deg, f.longitude_deg, f.altitude_m});
    if (f.fix_valid && plane_) r_.gps_track_world.emplace_back(f.t_ns, p);
    odo_.addGps(f, p);
    ++r_.gps;
  }
  void frame(const CameraFrame& f, TimeNs arrival_ns = kArrivalUnknown) {
    if (rec_) rec_->writeFrame(f, arrival_ns);
    r_.poses.push_back(odo_.addFrame(f));
    ++r_.frames;
  }

 private:
  Odometry& odo_;
  Recorder* rec_;
  SessionResult& r_;
  std::optional<wire::LocalTangentPlane> plane_;
};

template <class Src>
void collectCounters(SessionResult& r, const char* name, Src* s) {
  if (s) r.counters.emplace_back(std::string(name) + " " + s->describe(), s->counters());
}

}  // namespace

SessionResult runReplay(CameraSource* camera, ImuSource* imu, GpsSource* gps, Odometry& odometry, Recorder* recorder,
                        const SessionOptions& options) {
  options.validate();
  SessionResult r;
  Dispatcher d(odometry, recorder, options, r);
  std::optional<CameraFrame> cf;
  std::optional<ImuSample> is;
  std::optional<GpsFix> gf;
  auto pull = [](auto* src, auto& slot) {
    if (!src || slot) return;
    typename std::remove_reference_t<decltype(slot)>::value_type v;
    if (src->next(v, 1000) == ReadStatus::kOk) slot = std::move(v);
  };
  // The recorded order first: each row names the stream whose next message comes now.
  for (std::size_t row = 0; row < options.replay_order.size(); ++row) {
    const ArrivalRow& a = options.replay_order[row];
    bool ok = false;
    switch (a.stream) {
      case StreamKind::kImu:
        pull(imu, is);
        ok = is && is->t_ns == a.t_ns;
        if (ok) {
          d.imu(*is);
          is.reset();
        }
        break;
      case StreamKind::kGps:
        pull(gps, gf);
        ok = gf && gf->t_ns == a.t_ns;
        if (ok) {
          d.gps(*gf);
          gf.reset();
        }
        break;
      case StreamKind::kCamera:
        pull(camera, cf);
        ok = cf && cf->t_ns == a.t_ns;
        if (ok) {
          d.frame(*cf);
          cf.reset();
        }
        break;
    }
    if (!ok) {
      r.warnings.push_back("arrival order row " + std::to_string(row + 1) + " (" + toString(a.stream) + " t_ns " +
                           std::to_string(a.t_ns) + ") does not match the log's next " + toString(a.stream) +
                           " message: the rest is merged by timestamp");
      break;
    }
    ++r.replayed_in_recorded_order;
  }
  const bool had_order = !options.replay_order.empty();
  std::uint64_t merged = 0;
  for (;;) {
    pull(camera, cf);
    pull(imu, is);
    pull(gps, gf);
    if (!cf && !is && !gf) break;
    ++merged;
    // Smallest timestamp first; on ties IMU, then GPS, then the frame (the frame sees both).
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
  }
  if (had_order && merged > 0 && r.replayed_in_recorded_order == options.replay_order.size())
    r.warnings.push_back(std::to_string(merged) + " messages of the log are not in its arrival order: merged by timestamp");
  collectCounters(r, "camera", camera);
  collectCounters(r, "imu", imu);
  collectCounters(r, "gps", gps);
  if (recorder) recorder->finish(r.counters);
  return r;
}

SessionResult runLive(CameraSource* camera, ImuSource* imu, GpsSource* gps, Odometry& odometry, Recorder* recorder,
                      const SessionOptions& options, const std::atomic<bool>* stop) {
  options.validate();
  SessionResult r;
  Dispatcher d(odometry, recorder, options, r);
  using Msg = std::variant<CameraFrame, ImuSample, GpsFix>;
  struct Arrived {
    Msg msg;
    TimeNs arrival_ns;  ///< when its reader got it: recorded with the dispatch order
  };
  std::mutex m;
  std::condition_variable cv;
  std::deque<Arrived> queue;
  std::atomic<bool> quit{false};
  std::atomic<int> running{0};
  std::atomic<bool> imu_done{imu == nullptr}, camera_done{camera == nullptr}, gps_done{gps == nullptr};
  std::uint64_t dispatched_seq = 0;
  std::vector<std::string> warnings;
  std::vector<std::thread> threads;
  auto reader = [&](auto* src, const char* name) {
    if (!src) return;
    ++running;
    threads.emplace_back([&, src, name]() {
      typename std::remove_pointer_t<decltype(src)>* s = src;
      TimeNs last_ok = monotonicNowNs();
      bool reported = false;
      for (;;) {
        if (quit.load()) break;
        using T = std::conditional_t<std::is_base_of_v<CameraSource, std::remove_pointer_t<decltype(src)>>, CameraFrame,
                                     std::conditional_t<std::is_base_of_v<ImuSource, std::remove_pointer_t<decltype(src)>>,
                                                        ImuSample, GpsFix>>;
        T v;
        ReadStatus st;
        try {
          st = s->next(v, 200);
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lk(m);
          warnings.push_back(std::string(name) + ": " + e.what());
          break;
        }
        if (st == ReadStatus::kEnd) break;
        if (st == ReadStatus::kTimeout) {
          if (!reported && monotonicNowNs() - last_ok > static_cast<TimeNs>(options.idle_timeout_ms) * 1'000'000) {
            std::lock_guard<std::mutex> lk(m);
            warnings.push_back(std::string(name) + " silent for " + std::to_string(options.idle_timeout_ms) + " ms");
            reported = true;
            break;
          }
          continue;
        }
        last_ok = monotonicNowNs();
        {
          std::lock_guard<std::mutex> lk(m);
          queue.push_back({Msg(std::move(v)), last_ok});
        }
        cv.notify_one();
      }
      if (std::string(name) == "imu") imu_done = true;
      if (std::string(name) == "camera") camera_done = true;
      if (std::string(name) == "gps") gps_done = true;
      --running;
      cv.notify_one();
    });
  };
  reader(camera, "camera");
  reader(imu, "imu");
  reader(gps, "gps");
  const TimeNs t0 = monotonicNowNs();
  TimeNs next_status = t0 + kNsPerSecond;
  // A small reorder buffer keyed by the instant each message left its sensor: IMU samples and
  // frames at their stamps, GPS fixes at epoch + the receiver's latency when it is known (else at
  // their arrival). A message goes to the estimator once every live IMU / camera stream has
  // passed its key and, with a known GPS latency, `gps_transport_allowance_ms` has passed since
  // it (a fix delayed that much still gets in), or once it is `reorder_window_ms` old. So the
  // bench's transport delays (a loaded machine, a frame's transfer, gpsd) do not reorder what
  // the estimator sees, and a frame never comes before the gyro samples around it.
  struct Pending {
    TimeNs key;
    int rank;  // ties: IMU, GPS, frame (the replay merge's rule)
    std::uint64_t seq;
    Arrived a;
  };
  std::vector<Pending> buffer;
  std::uint64_t seq = 0;
  const TimeNs window_ns = static_cast<TimeNs>(options.reorder_window_ms) * 1'000'000;
  // Per stream (0 camera, 1 imu): the latest key and when it last delivered.
  TimeNs last_key[2] = {INT64_MIN, INT64_MIN};
  TimeNs last_seen[2] = {INT64_MIN, INT64_MIN};
  const bool present[2] = {camera != nullptr, imu != nullptr};
  TimeNs first_arrival = INT64_MIN, last_dispatched_key = INT64_MIN;
  auto dispatch = [&](const Arrived& a) {
    if (auto* f = std::get_if<CameraFrame>(&a.msg)) d.frame(*f, a.arrival_ns);
    else if (auto* i = std::get_if<ImuSample>(&a.msg)) d.imu(*i, a.arrival_ns);
    else d.gps(std::get<GpsFix>(a.msg), a.arrival_ns);
  };
  const bool gps_keyed_by_epoch = options.gps_latency_ms >= 0;
  const TimeNs gps_latency_ns = static_cast<TimeNs>(options.gps_latency_ms * 1e6);
  const TimeNs gps_allowance_ns = static_cast<TimeNs>(options.gps_transport_allowance_ms) * 1'000'000;
  auto accept = [&](Arrived a) {
    TimeNs key = a.arrival_ns;
    int rank = 1;
    if (auto* g = std::get_if<GpsFix>(&a.msg); g && gps_keyed_by_epoch) key = g->t_ns + gps_latency_ns;
    if (auto* f = std::get_if<CameraFrame>(&a.msg)) {
      key = f->t_ns;
      rank = 2;
      last_key[0] = std::max(last_key[0], key);
      last_seen[0] = a.arrival_ns;
    } else if (auto* i = std::get_if<ImuSample>(&a.msg)) {
      key = i->t_ns;
      rank = 0;
      last_key[1] = std::max(last_key[1], key);
      last_seen[1] = a.arrival_ns;
    }
    if (first_arrival == INT64_MIN) first_arrival = a.arrival_ns;
    buffer.push_back({key, rank, seq++, std::move(a)});
  };
  auto release = [&](bool all) {
    if (buffer.empty()) return;
    if (window_ns == 0) {  // plain arrival order
      for (const auto& p : buffer) dispatch(p.a);
      buffer.clear();
      return;
    }
    const TimeNs now = monotonicNowNs();
    TimeNs watermark = now;
    if (gps && gps_keyed_by_epoch && !gps_done.load()) watermark = now - gps_allowance_ns;
    for (int s = 0; s < 2; ++s) {
      if (!present[s] || (s == 1 && imu_done.load()) || (s == 0 && camera_done.load())) continue;
      // A stream silent for the window (or never heard from within it) is not waited for.
      const TimeNs seen = last_seen[s] != INT64_MIN ? last_seen[s] : first_arrival;
      if (seen == INT64_MIN || now - seen > window_ns) continue;
      watermark = std::min(watermark, last_key[s]);
    }
    std::stable_sort(buffer.begin(), buffer.end(), [](const Pending& x, const Pending& y) {
      return x.key != y.key ? x.key < y.key : x.rank != y.rank ? x.rank < y.rank : x.seq < y.seq;
    });
    std::size_t n = 0;
    for (; n < buffer.size(); ++n) {
      const Pending& p = buffer[n];
      const bool old = now - p.a.arrival_ns > window_ns;
      if (!all && p.key > watermark && !old) break;
      if (!all && p.key > watermark) ++r.released_by_window;
      if (p.key < last_dispatched_key) ++r.out_of_order;  // arrived after a later one was handed over
      last_dispatched_key = std::max(last_dispatched_key, p.key);
      r.max_reorder_wait_ms = std::max(r.max_reorder_wait_ms, static_cast<double>(now - p.a.arrival_ns) * 1e-6);
      if (p.seq != dispatched_seq) ++r.reordered;
      dispatched_seq = p.seq + 1;
      dispatch(p.a);
    }
    buffer.erase(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n));
  };
  for (;;) {
    std::deque<Arrived> batch;
    {
      std::unique_lock<std::mutex> lk(m);
      cv.wait_for(lk, std::chrono::milliseconds(100), [&] { return !queue.empty() || running.load() == 0; });
      batch.swap(queue);
    }
    for (auto& a : batch) accept(std::move(a));
    release(false);
    const TimeNs now = monotonicNowNs();
    if (options.status_line && now >= next_status) {
      next_status += kNsPerSecond;
      const std::string st = r.poses.empty() ? std::string("-") : std::string(toString(r.poses.back().status));
      std::fprintf(stderr, "\r[%6.1f s] imu %llu  gps %llu  frames %llu  status %-12s", nsToSeconds(now - t0),
                   static_cast<unsigned long long>(r.imu), static_cast<unsigned long long>(r.gps),
                   static_cast<unsigned long long>(r.frames), st.c_str());
      std::fflush(stderr);
    }
    const bool timed_out = options.duration_s > 0 && now - t0 >= secondsToNs(options.duration_s);
    const bool stopped = stop && stop->load();
    if (timed_out || stopped) quit = true;
    if (batch.empty() && running.load() == 0) break;
  }
  release(true);
  quit = true;
  for (auto& t : threads) t.join();
  if (options.status_line) std::fprintf(stderr, "\n");
  r.warnings = warnings;
  collectCounters(r, "camera", camera);
  collectCounters(r, "imu", imu);
  collectCounters(r, "gps", gps);
  if (recorder) recorder->finish(r.counters);
  return r;
}

void writeTum(const std::string& path, const std::vector<PoseEstimate>& poses) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write trajectory '" + path + "'");
  f << "# t_s x y z qx qy qz qw (T_world_cam, world ENU)\n";
  char buf[256];
  for (const auto& p : poses) {
    const Eigen::Vector3d t = p.T_world_cam.translation();
    const Eigen::Quaterniond q(p.T_world_cam.rotation());
    std::snprintf(buf, sizeof buf, "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", nsToSeconds(p.t_ns), t.x(), t.y(), t.z(),
                  q.x(), q.y(), q.z(), q.w());
    f << buf;
  }
}

}  // namespace tamar::hil
