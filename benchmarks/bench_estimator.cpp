// Estimator latency (one core): per-frame cost at 800x600 with ~300 tracks, split into tracking,
// solving and refinement, beside the KLT call alone on the same frames; each estimator of `tamar
// run` (paper, opengv2pt, essential5pt, deadreckoning) through its whole addFrame on the same
// images, with its ratio to KLT alone under the tracker's own options (BM_EstimatorPerFrame); and
// the translation solver and MLESAC beside OpenGV's on the same correspondences. Figures are
// printed as counters.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <memory>
#include <numeric>
#include <string>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/relative_pose/methods.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/relative_pose/TranslationOnlySacProblem.hpp>

#include "tamar/estimator/dead_reckoning.hpp"
#include "tamar/estimator/mlesac.hpp"
#include "tamar/ours/tamar_odometry.hpp"
#include "tamar/peers/peer_odometry.hpp"
#include "tamar/synthetic/bank_sequence.hpp"
#include "tamar/estimator/visual_odometry.hpp"
#include "tamar/synthetic/correspondences.hpp"
#include "tamar/synthetic/plane_sequence.hpp"

namespace {

using namespace tamar;

const synthetic::PlaneSequence& sequence() {
  static const synthetic::PlaneSequence seq = [] {
    synthetic::PlaneSequenceOptions o;
    o.duration_s = 4.0;
    o.seed = 11;
    return synthetic::makePlaneSequence(o);
  }();
  return seq;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

// The whole façade over the sequence; GPS for the first 0.5 s, then VO only. Per-frame figures
// are over the VO-only frames.
void BM_VoPerFrame(benchmark::State& state) {
  const auto& seq = sequence();
  std::vector<double> total, track, solve, refine;
  for (auto _ : state) {
    VoOptions opt;
    opt.camera = seq.camera;
    opt.R_world_imu_initial = seq.R_world_cam.front();
    VisualOdometry vo(opt);
    std::size_t i_imu = 0, i_gps = 0;
    for (const auto& frame : seq.frames) {
      while (i_imu < seq.imu.size() && seq.imu[i_imu].t_ns <= frame.t_ns) vo.addImu(seq.imu[i_imu++]);
      while (i_gps < seq.gps_t_ns.size() && seq.gps_t_ns[i_gps] <= frame.t_ns) {
        GpsFix fix;
        fix.t_ns = seq.gps_t_ns[i_gps];
        fix.fix_valid = nsToSeconds(fix.t_ns) < 0.5;
        fix.quality = fix.fix_valid ? GpsQuality::kGps : GpsQuality::kNoFix;
        fix.speed_over_ground_mps = seq.gps_speed_mps[i_gps];
        fix.course_over_ground_deg = seq.gps_course_deg[i_gps];
        fix.hdop = 1.0;
        fix.satellites = 9;
        vo.addGps(fix, seq.gps_p_in_world[i_gps]);
        ++i_gps;
      }
      const auto t0 = std::chrono::steady_clock::now();
      const auto pose = vo.addFrame(frame);
      const auto t1 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(pose);
      if (pose.status != TrackingStatus::kTracking) continue;
      total.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      track.push_back(vo.lastTimings().tracking_ms);
      solve.push_back(vo.lastTimings().solving_ms);
      refine.push_back(vo.lastTimings().refinement_ms);
    }
  }
  if (total.empty()) {
    state.SkipWithError("no tracking frames");
    return;
  }
  state.counters["frame_median_ms"] = percentile(total, 0.5);
  state.counters["frame_p99_ms"] = percentile(total, 0.99);
  state.counters["tracking_median_ms"] = percentile(track, 0.5);
  state.counters["solving_median_ms"] = percentile(solve, 0.5);
  state.counters["refinement_median_ms"] = percentile(refine, 0.5);
  state.counters["frames"] = static_cast<double>(total.size());
}
BENCHMARK(BM_VoPerFrame)->Unit(benchmark::kMillisecond)->Iterations(2);

// KLT alone: pyramids + forward calcOpticalFlowPyrLK of 300 corners between consecutive frames.
void BM_KltAlone(benchmark::State& state) {
  const auto& seq = sequence();
  std::vector<double> per;
  for (auto _ : state) {
    for (std::size_t f = 1; f < seq.frames.size(); ++f) {
      std::vector<cv::Point2f> p0;
      cv::goodFeaturesToTrack(seq.frames[f - 1].image, p0, 300, 0.01, 12.0);  // not timed below
      const auto t0 = std::chrono::steady_clock::now();
      std::vector<cv::Mat> a, b;
      cv::buildOpticalFlowPyramid(seq.frames[f - 1].image, a, cv::Size(21, 21), 3);
      cv::buildOpticalFlowPyramid(seq.frames[f].image, b, cv::Size(21, 21), 3);
      std::vector<cv::Point2f> p1;
      std::vector<uchar> st;
      std::vector<float> err;
      cv::calcOpticalFlowPyrLK(a, b, p0, p1, st, err, cv::Size(21, 21), 3);
      const auto t1 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(p1.data());
      per.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
  }
  state.counters["klt_median_ms"] = percentile(per, 0.5);
  state.counters["klt_p99_ms"] = percentile(per, 0.99);
}
BENCHMARK(BM_KltAlone)->Unit(benchmark::kMillisecond)->Iterations(2);

// Every estimator of `tamar run` on one image sequence (8 s at 15 Hz, GPS for the first 4 s, then
// an outage), each through its whole addFrame (its own tracker included), options as the wiring
// gives them (estimator_config.cpp: the peers and dead reckoning take the paper's front end).
// Beside it, on the same frames and right after (same load): KLT alone with the tracker's own
// options (TrackerOptions: window, levels, iterations, epsilon, max_features corners), the least
// any KLT front end pays per frame: the current frame's pyramid and one forward
// calcOpticalFlowPyrLK (the corners, detected beforehand, are not timed). klt_ratio = the
// estimator's median over KLT's median.
/// CPU time of the calling thread (ms): what a frame costs, much less sensitive than wall time to
/// other processes on a shared machine (everything runs on this thread: cv::setNumThreads(1)).
double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

const synthetic::PlaneSequence& budgetSequence() {
  static const synthetic::PlaneSequence seq = [] {
    synthetic::PlaneSequenceOptions o;
    o.duration_s = 8.0;
    o.seed = 11;
    return synthetic::makePlaneSequence(o);
  }();
  return seq;
}
constexpr double kBudgetGpsS = 4.0;

std::unique_ptr<Odometry> makeEstimator(const std::string& name, const synthetic::PlaneSequence& seq) {
  VoOptions paper;
  paper.camera = seq.camera;
  paper.R_world_imu_initial = seq.R_world_cam.front();
  paper.validate();
  if (name == "paper") return std::make_unique<VisualOdometry>(paper);
  if (name == "deadreckoning") {
    DeadReckoningOptions o;
    o.front_end = paper.frontEnd();
    o.hold_height = paper.height_sigma_m > 0.0;
    return std::make_unique<DeadReckoning>(o);
  }
  if (name == "tamar") {
    ours::TamarOptions t;
    t.camera = seq.camera;
    t.vo.setFocal(t.camera.fx_px);
    t.front_end = paper.frontEnd();
    t.water_mask_below_horizon_deg = paper.water_mask_below_horizon_deg;
    return std::make_unique<ours::TamarOdometry>(t);
  }
  peers::PeerOptions o;
  o.camera = seq.camera;
  o.vo.setFocal(o.camera.fx_px);
  o.front_end = paper.frontEnd();
  o.water_mask_below_horizon_deg = paper.water_mask_below_horizon_deg;
  o.validate();
  return std::make_unique<peers::PeerOdometry>(
      name == "essential5pt" ? peers::PeerMethod::kEssential5pt : peers::PeerMethod::kOpengv2pt, o);
}

/// KLT alone under `t`'s options between consecutive frames: wall and CPU ms per frame.
void kltAlonePerFrame(const synthetic::PlaneSequence& seq, const TrackerOptions& t, std::vector<double>& per,
                      std::vector<double>& per_cpu) {
  const cv::Size win(t.klt_window_px, t.klt_window_px);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, t.klt_max_iterations, t.klt_epsilon);
  // Two pyramids in turn, as FeatureTracker keeps them: buildOpticalFlowPyramid reuses the buffers
  // of matching levels, so no frame pays for fresh pages. (A new pyramid each frame page-faults on
  // its ~1.5 MB, and how much that costs varies from run to run on a virtual machine: the median
  // swung 2.7-4.5 ms, and flattered every ratio.)
  std::vector<cv::Mat> prev, cur;
  cv::buildOpticalFlowPyramid(seq.frames.front().image, prev, win, t.klt_pyramid_levels);
  for (std::size_t f = 1; f < seq.frames.size(); ++f) {
    std::vector<cv::Point2f> p0;
    cv::goodFeaturesToTrack(seq.frames[f - 1].image, p0, t.max_features, t.quality_level, t.min_distance_px, cv::noArray(),
                            t.block_size);  // not timed
    const double c0 = threadCpuMs();
    const auto t0 = std::chrono::steady_clock::now();
    cv::buildOpticalFlowPyramid(seq.frames[f].image, cur, win, t.klt_pyramid_levels);
    std::vector<cv::Point2f> p1;
    std::vector<uchar> st;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(prev, cur, p0, p1, st, err, win, t.klt_pyramid_levels, crit);
    const auto t1 = std::chrono::steady_clock::now();
    per_cpu.push_back(threadCpuMs() - c0);
    benchmark::DoNotOptimize(p1.data());
    per.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    std::swap(prev, cur);
  }
}

void BM_EstimatorPerFrame(benchmark::State& state, const std::string& name) {
  const auto& seq = budgetSequence();
  std::vector<double> all, all_cpu, outage, klt, klt_cpu;
  for (auto _ : state) {
    auto est = makeEstimator(name, seq);
    std::size_t i_imu = 0, i_gps = 0;
    for (std::size_t k = 0; k < seq.frames.size(); ++k) {
      const auto& frame = seq.frames[k];
      while (i_imu < seq.imu.size() && seq.imu[i_imu].t_ns <= frame.t_ns) est->addImu(seq.imu[i_imu++]);
      while (i_gps < seq.gps_t_ns.size() && seq.gps_t_ns[i_gps] <= frame.t_ns) {
        GpsFix fix;
        fix.t_ns = seq.gps_t_ns[i_gps];
        fix.fix_valid = nsToSeconds(fix.t_ns) < kBudgetGpsS;
        fix.quality = fix.fix_valid ? GpsQuality::kGps : GpsQuality::kNoFix;
        fix.speed_over_ground_mps = seq.gps_speed_mps[i_gps];
        fix.course_over_ground_deg = seq.gps_course_deg[i_gps];
        fix.hdop = 1.0;
        fix.satellites = 9;
        est->addGps(fix, seq.gps_p_in_world[i_gps]);
        ++i_gps;
      }
      const double c0 = threadCpuMs();
      const auto t0 = std::chrono::steady_clock::now();
      const auto pose = est->addFrame(frame);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      const double cpu_ms = threadCpuMs() - c0;
      benchmark::DoNotOptimize(pose);
      if (k == 0) continue;  // the first frame only detects
      all.push_back(ms);
      all_cpu.push_back(cpu_ms);
      if (nsToSeconds(frame.t_ns) >= kBudgetGpsS) outage.push_back(cpu_ms);
    }
    kltAlonePerFrame(seq, TrackerOptions{}, klt, klt_cpu);
  }
  // CPU figures first (the budget's), wall beside them.
  const double median = percentile(all_cpu, 0.5), klt_median = percentile(klt_cpu, 0.5);
  state.counters["cpu_median_ms"] = median;
  state.counters["cpu_p99_ms"] = percentile(all_cpu, 0.99);
  state.counters["cpu_outage_median_ms"] = percentile(outage, 0.5);
  state.counters["klt_cpu_median_ms"] = klt_median;
  state.counters["klt_ratio"] = median / klt_median;
  state.counters["wall_median_ms"] = percentile(all, 0.5);
  state.counters["klt_wall_median_ms"] = percentile(klt, 0.5);
  state.counters["wall_klt_ratio"] = percentile(all, 0.5) / percentile(klt, 0.5);
  state.counters["frames"] = static_cast<double>(all.size());
}
BENCHMARK_CAPTURE(BM_EstimatorPerFrame, tamar, std::string("tamar"))->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_EstimatorPerFrame, paper, std::string("paper"))->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_EstimatorPerFrame, opengv2pt, std::string("opengv2pt"))->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_EstimatorPerFrame, essential5pt, std::string("essential5pt"))->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_EstimatorPerFrame, deadreckoning, std::string("deadreckoning"))->Unit(benchmark::kMillisecond)->Iterations(2);

// Same correspondences for both robust estimators: 300 points 3 m - 5 km, 1 px, 20 % outliers.
const synthetic::CorrespondenceScene& correspondences() {
  static const synthetic::CorrespondenceScene sc = [] {
    synthetic::CorrespondenceOptions o;
    o.points_per_view = 300;
    o.outlier_fraction = 0.2;
    o.seed = 5;
    return synthetic::makeCorrespondences(o);
  }();
  return sc;
}

Eigen::Matrix3d relativeRotation() {
  const auto& sc = correspondences();
  return sc.views[0].R_world_cam.transpose() * sc.views[1].R_world_cam;
}

void BM_OursLinearSolve(benchmark::State& state) {
  const auto& sc = correspondences();
  const Eigen::Matrix3d R = relativeRotation();
  for (auto _ : state) benchmark::DoNotOptimize(solveBaselineDirection(R, sc.observations[0]));
}
BENCHMARK(BM_OursLinearSolve)->Unit(benchmark::kMicrosecond);

void BM_OpenGvTwopt(benchmark::State& state) {
  const auto& sc = correspondences();
  opengv::bearingVectors_t f1, f2;
  for (const auto& c : sc.observations[0]) {
    f1.push_back(c.m_home.normalized());
    f2.push_back(c.m_cur.normalized());
  }
  opengv::relative_pose::CentralRelativeAdapter adapter(f1, f2, relativeRotation());
  for (auto _ : state) benchmark::DoNotOptimize(opengv::relative_pose::twopt(adapter, true, 0, 1));
}
BENCHMARK(BM_OpenGvTwopt)->Unit(benchmark::kMicrosecond);

void BM_OursMlesac(benchmark::State& state) {
  const auto& sc = correspondences();
  const Eigen::Matrix3d R = relativeRotation();
  TranslationMlesac mlesac;
  int iters = 0;
  for (auto _ : state) {
    const auto res = mlesac.estimateDirection(R, sc.observations[0]);
    iters = res.iterations;
    benchmark::DoNotOptimize(res.b_home_unit);
  }
  state.counters["hypotheses"] = iters;
}
BENCHMARK(BM_OursMlesac)->Unit(benchmark::kMicrosecond);

void BM_OpenGvRansac(benchmark::State& state) {
  const auto& sc = correspondences();
  opengv::bearingVectors_t f1, f2;
  for (const auto& c : sc.observations[0]) {
    f1.push_back(c.m_home.normalized());
    f2.push_back(c.m_cur.normalized());
  }
  opengv::relative_pose::CentralRelativeAdapter adapter(f1, f2, relativeRotation());
  using Problem = opengv::sac_problems::relative_pose::TranslationOnlySacProblem;
  int iters = 0;
  for (auto _ : state) {
    opengv::sac::Ransac<Problem> ransac;
    ransac.sac_model_ = std::make_shared<Problem>(adapter, false);
    ransac.threshold_ = 1.0 - std::cos(std::atan(2.0 / 660.0));
    ransac.max_iterations_ = 1000;
    ransac.computeModel();
    iters = ransac.iterations_;
    benchmark::DoNotOptimize(ransac.model_coefficients_);
  }
  state.counters["hypotheses"] = iters;
}
BENCHMARK(BM_OpenGvRansac)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // one core, as the target says
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// The keyframe peers' pipeline after the tracker (tracks given: the KLT cost is BM_KltAlone's, the
// same tracker), per frame, on the synthetic bank passage (25-150 m, 0.15 m per frame, ~250
// tracks): 10 s of GPS, then 20 s of outage. Keyframe frames carry the bundle adjustment.
/// `make(seq)` gives the estimator (with addTracks), `keyframes(est)` its keyframe count.
template <class Make, class Keyframes>
void afterTrackerPerFrame(benchmark::State& state, Make make, Keyframes keyframes_of) {
  static const synthetic::BankSequence seq = [] {
    synthetic::BankSequenceOptions o;
    o.duration_s = 30.0;
    o.outage_start_s = 10.0;
    o.seed = 31;
    return synthetic::makeBankSequence(o);
  }();
  std::vector<double> all, keyframes;
  for (auto _ : state) {
    auto est = make(seq);
    std::size_t i_imu = 0, i_gps = 0;
    for (std::size_t k = 0; k < seq.frame_t_ns.size(); ++k) {
      const TimeNs t = seq.frame_t_ns[k];
      while (i_imu < seq.imu.size() && seq.imu[i_imu].t_ns <= t) est->addImu(seq.imu[i_imu++]);
      while (i_gps < seq.gps.size() && seq.gps[i_gps].t_ns <= t) {
        est->addGps(seq.gps[i_gps], seq.gps_p_in_world[i_gps]);
        ++i_gps;
      }
      const std::size_t kf_before = keyframes_of(*est);
      const auto t0 = std::chrono::steady_clock::now();
      const auto pose = est->addTracks(t, seq.tracks[k]);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      benchmark::DoNotOptimize(pose);
      all.push_back(ms);
      if (keyframes_of(*est) != kf_before) keyframes.push_back(ms);
    }
  }
  state.counters["frame_median_ms"] = percentile(all, 0.5);
  state.counters["frame_mean_ms"] = std::accumulate(all.begin(), all.end(), 0.0) / static_cast<double>(all.size());
  state.counters["frame_p99_ms"] = percentile(all, 0.99);
  state.counters["keyframe_median_ms"] = keyframes.empty() ? 0.0 : percentile(keyframes, 0.5);
  state.counters["keyframe_share"] = static_cast<double>(keyframes.size()) / static_cast<double>(all.size());
}
void peerPerFrame(benchmark::State& state, peers::PeerMethod method) {
  afterTrackerPerFrame(
      state,
      [method](const synthetic::BankSequence& seq) {
        peers::PeerOptions o;
        o.camera = seq.camera;
        o.front_end.orientation.R_cam_imu = seq.R_cam_imu;
        return std::make_unique<peers::PeerOdometry>(method, o);
      },
      [](const peers::PeerOdometry& p) { return p.vo().keyframes().size(); });
}
void BM_PeerEssential5ptPerFrame(benchmark::State& state) { peerPerFrame(state, peers::PeerMethod::kEssential5pt); }
void BM_PeerOpengv2ptPerFrame(benchmark::State& state) { peerPerFrame(state, peers::PeerMethod::kOpengv2pt); }
BENCHMARK(BM_PeerEssential5ptPerFrame)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_PeerOpengv2ptPerFrame)->Unit(benchmark::kMillisecond)->Iterations(1);
// tamar's pipeline after the tracker (docs/tamar.md), on the same passage.
void BM_TamarPerFrame(benchmark::State& state) {
  afterTrackerPerFrame(
      state,
      [](const synthetic::BankSequence& seq) {
        ours::TamarOptions o;
        o.camera = seq.camera;
        o.front_end.orientation.R_cam_imu = seq.R_cam_imu;
        return std::make_unique<ours::TamarOdometry>(o);
      },
      [](const ours::TamarOdometry& t) { return t.stats().keyframes; });
}
BENCHMARK(BM_TamarPerFrame)->Unit(benchmark::kMillisecond)->Iterations(1);
