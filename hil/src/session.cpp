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

namespace tamar::hil {

void SessionOptions::validate() const {
  if (duration_s < 0) throw std::invalid_argument("SessionOptions.duration_s: must be >= 0");
  if (idle_timeout_ms <= 0) throw std::invalid_argument("SessionOptions.idle_timeout_ms: must be > 0");
  if (origin) origin->validate();
}

namespace {

/// Hands one message to the estimator and the recorder.
class Dispatcher {
 public:
  Dispatcher(Odometry& odo, Recorder* rec, const SessionOptions& o, SessionResult& r) : odo_(odo), rec_(rec), r_(r) {
    if (o.origin) plane_.emplace(*o.origin);
  }
  void imu(const ImuSample& s) {
    if (rec_) rec_->writeImu(s);
    odo_.addImu(s);
    ++r_.imu;
  }
  void gps(const GpsFix& f) {
    if (rec_) rec_->writeGps(f);
    if (!plane_ && f.fix_valid) plane_.emplace(sim::GeodeticPoint{f.latitude_deg, f.longitude_deg, f.altitude_m});
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    if (plane_) p = plane_->toEnu({f.latitude_deg, f.longitude_deg, f.altitude_m});
    if (f.fix_valid && plane_) r_.gps_track_world.emplace_back(f.t_ns, p);
    odo_.addGps(f, p);
    ++r_.gps;
  }
  void frame(const CameraFrame& f) {
    if (rec_) rec_->writeFrame(f);
    r_.poses.push_back(odo_.addFrame(f));
    ++r_.frames;
  }

 private:
  Odometry& odo_;
  Recorder* rec_;
  SessionResult& r_;
  std::optional<sim::LocalTangentPlane> plane_;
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
  for (;;) {
    pull(camera, cf);
    pull(imu, is);
    pull(gps, gf);
    if (!cf && !is && !gf) break;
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
  std::mutex m;
  std::condition_variable cv;
  std::deque<Msg> queue;
  std::atomic<bool> quit{false};
  std::atomic<int> running{0};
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
          queue.emplace_back(std::move(v));
        }
        cv.notify_one();
      }
      --running;
      cv.notify_one();
    });
  };
  reader(camera, "camera");
  reader(imu, "imu");
  reader(gps, "gps");
  const TimeNs t0 = monotonicNowNs();
  TimeNs next_status = t0 + kNsPerSecond;
  for (;;) {
    std::deque<Msg> batch;
    {
      std::unique_lock<std::mutex> lk(m);
      cv.wait_for(lk, std::chrono::milliseconds(100), [&] { return !queue.empty() || running.load() == 0; });
      batch.swap(queue);
    }
    for (auto& msg : batch) {
      if (auto* f = std::get_if<CameraFrame>(&msg)) d.frame(*f);
      else if (auto* i = std::get_if<ImuSample>(&msg)) d.imu(*i);
      else d.gps(std::get<GpsFix>(msg));
    }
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
    std::snprintf(buf, sizeof buf, "%.9f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", nsToSeconds(p.t_ns), t.x(), t.y(), t.z(),
                  q.x(), q.y(), q.z(), q.w());
    f << buf;
  }
}

}  // namespace tamar::hil
