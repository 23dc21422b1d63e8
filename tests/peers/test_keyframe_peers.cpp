// The keyframe peers end to end on a synthetic river passage in the scenarios' regime (a bank at
// 25-150 m, 0.15 m per frame, wave rotation, 0.5 px noise, breaking and drifting tracks): the
// whole PeerOdometry after the tracker, fed IMU, GPS and tracks in time order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "tamar/peers/peer_odometry.hpp"
#include "tamar/synthetic/bank_sequence.hpp"

namespace tamar::peers {
namespace {

std::size_t frameAt(const synthetic::BankSequence& seq, TimeNs t) {
  return static_cast<std::size_t>(std::lower_bound(seq.frame_t_ns.begin(), seq.frame_t_ns.end(), t) - seq.frame_t_ns.begin());
}

struct PeerRun {
  std::vector<PoseEstimate> poses;
  PeerStats stats;
  std::vector<KeyframeRecord> keyframes;
};

PeerRun runPeer(PeerMethod method, const synthetic::BankSequence& seq, PeerScale scale = PeerScale::kMap,
                const KeyframeVoOptions& vo = {}, KeyframeVo::WindowProblem* last_window = nullptr,
                const std::function<void(PeerOptions&)>& tweak = nullptr) {
  PeerOptions o;
  if (tweak) tweak(o);
  o.vo = vo;
  o.camera = seq.camera;
  o.front_end.orientation.R_cam_imu = seq.R_cam_imu;
  o.scale = scale;
  PeerOdometry peer(method, o);
  std::size_t i_imu = 0, i_gps = 0;
  PeerRun run;
  for (std::size_t k = 0; k < seq.frame_t_ns.size(); ++k) {
    const TimeNs t = seq.frame_t_ns[k];
    while (i_imu < seq.imu.size() && seq.imu[i_imu].t_ns <= t) peer.addImu(seq.imu[i_imu++]);
    while (i_gps < seq.gps.size() && seq.gps[i_gps].t_ns <= t) {
      peer.addGps(seq.gps[i_gps], seq.gps_p_in_world[i_gps]);
      ++i_gps;
    }
    run.poses.push_back(peer.addTracks(t, seq.tracks[k]));
  }
  run.stats = peer.stats();
  run.keyframes = peer.vo().keyframes();
  if (last_window) *last_window = peer.vo().lastWindow();
  return run;
}

// Distance (m) from the first outage frame to the last, estimated and true.
struct OutageDistance {
  double estimated = 0.0, truth = 0.0, final_error = 0.0;
};
OutageDistance outageDistance(const synthetic::BankSequence& seq, const PeerRun& run, double outage_start_s) {
  const std::size_t a = frameAt(seq, secondsToNs(outage_start_s)), b = seq.frame_t_ns.size() - 1;
  OutageDistance d;
  d.estimated = (run.poses[b].T_world_cam.translation() - run.poses[a].T_world_cam.translation()).head<2>().norm();
  d.truth = (seq.T_world_cam[b].translation() - seq.T_world_cam[a].translation()).head<2>().norm();
  d.final_error = (run.poses[b].T_world_cam.translation() - seq.T_world_cam[b].translation()).head<2>().norm();
  return d;
}

synthetic::BankSequenceOptions passage(std::uint64_t seed) {
  synthetic::BankSequenceOptions o;
  o.duration_s = 56.0;     // 20 s of GPS (60 m), then a 108 m outage
  o.outage_start_s = 20.0;
  o.seed = seed;
  return o;
}

// One passage: the keyframe-to-keyframe direction error (90th percentile) and the map's scale
// drift over the outage.
struct PassageFigures {
  double direction_p90_deg = 0.0;
  double drift_per_100m = 0.0;  ///< fraction per 100 m of outage
  double rotation_drift_deg = 0.0;  ///< the attitude error's change over the outage
  int keyframe_pairs = 0;
  PeerRun run;
  std::size_t frames = 0;
};

PassageFigures measurePassage(PeerMethod method, std::uint64_t seed, const KeyframeVoOptions& vo = {},
                              KeyframeVo::WindowProblem* last_window = nullptr) {
  const auto opt = passage(seed);
  const auto seq = synthetic::makeBankSequence(opt);
  PassageFigures fig;
  fig.run = runPeer(method, seq, PeerScale::kMap, vo, last_window);
  fig.frames = seq.frame_t_ns.size();
  const auto& kfs = fig.run.keyframes;
  // Keyframe-to-keyframe direction in the first keyframe's camera frame, against the truth's.
  std::vector<double> err_deg;
  for (std::size_t i = 0; i + 1 < kfs.size(); ++i) {
    const auto& a = kfs[i];
    const auto& b = kfs[i + 1];
    if (a.epoch != b.epoch) continue;
    const auto& Ta = seq.T_world_cam[frameAt(seq, a.t_ns)];
    const auto& Tb = seq.T_world_cam[frameAt(seq, b.t_ns)];
    const Eigen::Vector3d est = a.pose.R_map_cam.transpose() * (b.pose.p_cam_in_map - a.pose.p_cam_in_map);
    const Eigen::Vector3d tru = Ta.linear().transpose() * (Tb.translation() - Ta.translation());
    err_deg.push_back(std::acos(std::clamp(est.normalized().dot(tru.normalized()), -1.0, 1.0)) * 180.0 / M_PI);
  }
  fig.keyframe_pairs = static_cast<int>(err_deg.size());
  if (err_deg.empty()) return fig;
  std::sort(err_deg.begin(), err_deg.end());
  fig.direction_p90_deg = err_deg[static_cast<std::size_t>(0.9 * static_cast<double>(err_deg.size() - 1))];
  // Scale drift: the map's own scale (keyframe distances against the truth's) over the 108 m
  // outage against the same over the 10 s before it; the similarity fitted to the noisy GPS
  // cancels out (its error is the registration's, not drift).
  auto mapRatio = [&](double t0_s, double t1_s) {
    double est = 0.0, tru = 0.0;
    for (std::size_t i = 0; i + 1 < kfs.size(); ++i) {
      const auto& a = kfs[i];
      const auto& b = kfs[i + 1];
      if (nsToSeconds(a.t_ns) < t0_s || nsToSeconds(b.t_ns) > t1_s || a.epoch != b.epoch) continue;
      est += (b.pose.p_cam_in_map - a.pose.p_cam_in_map).norm();
      tru += (seq.T_world_cam[frameAt(seq, b.t_ns)].translation() - seq.T_world_cam[frameAt(seq, a.t_ns)].translation()).norm();
    }
    return est / tru;
  };
  const double drift = mapRatio(opt.outage_start_s, opt.duration_s) / mapRatio(opt.outage_start_s - 10.0, opt.outage_start_s) - 1.0;
  const auto d = outageDistance(seq, fig.run, opt.outage_start_s);
  {
    const std::size_t a = frameAt(seq, secondsToNs(opt.outage_start_s + 0.5)), b = seq.frame_t_ns.size() - 1;
    const Eigen::Matrix3d Ea = fig.run.poses[a].T_world_cam.linear() * seq.T_world_cam[a].linear().transpose();
    const Eigen::Matrix3d Eb = fig.run.poses[b].T_world_cam.linear() * seq.T_world_cam[b].linear().transpose();
    fig.rotation_drift_deg = Eigen::AngleAxisd(Eb * Ea.transpose()).angle() * 180.0 / M_PI;
  }
  fig.drift_per_100m = std::abs(drift) * 100.0 / d.truth;
  std::printf("%s seed %llu: keyframe direction p90 %.2f deg, scale drift %.2f %% per 100 m, outage distance %.1f of %.1f m, "
              "map losses %d, rotation drift %.2f deg\n",
              method == PeerMethod::kEssential5pt ? "essential5pt" : "opengv2pt", static_cast<unsigned long long>(seed),
              fig.direction_p90_deg, 100.0 * fig.drift_per_100m, d.estimated, d.truth, fig.run.stats.map_losses,
              fig.rotation_drift_deg);
  return fig;
}

TEST(KeyframePeersOpengv2pt, KeyframeDirectionsAndScaleHoldWithoutGps) {
  const PassageFigures fig = measurePassage(PeerMethod::kOpengv2pt, 21);
  ASSERT_GE(fig.run.keyframes.size(), 20u);
  EXPECT_LT(fig.direction_p90_deg, 2.0) << "90th percentile of " << fig.keyframe_pairs << " keyframe directions";
  EXPECT_LT(fig.drift_per_100m, 0.01);
  EXPECT_EQ(fig.run.stats.map_losses, 0);
  const int bad = fig.run.stats.vo_statuses.count("degraded") ? fig.run.stats.vo_statuses.at("degraded") : 0;
  EXPECT_LT(bad, static_cast<int>(fig.frames) / 20);
  EXPECT_GT(fig.run.stats.map_points_created, 500u);
}

// Covisible keyframes (ORB-SLAM's local BA): keyframes that left the window are held in the
// adjustment with their observations of the window's points. They must be there, be held, see
// those points, and the map must keep its direction and scale as without them.
TEST(KeyframePeersOpengv2pt, CovisibleKeyframesAreHeldInTheAdjustment) {
  KeyframeVoOptions vo;
  vo.covisible_keyframes = 8;
  KeyframeVo::WindowProblem w;
  const PassageFigures fig = measurePassage(PeerMethod::kOpengv2pt, 21, vo, &w);
  ASSERT_GE(fig.run.keyframes.size(), 20u);
  const int extra = static_cast<int>(w.cameras.size()) - vo.window_keyframes;
  EXPECT_GT(extra, 0) << "no retired keyframe sees the last window's points";
  EXPECT_LE(extra, vo.covisible_keyframes);
  for (int k = 0; k < std::max(extra, 0); ++k) {
    EXPECT_TRUE(w.cameras[static_cast<std::size_t>(k)].fixed) << "covisible camera " << k;
    EXPECT_TRUE(std::any_of(w.observations.begin(), w.observations.end(), [&](const BaObservation& o) { return o.camera == k; }))
        << "covisible camera " << k << " has no observation";
    if (k > 0) {
      EXPECT_LT(w.cameras[static_cast<std::size_t>(k - 1)].t_s, w.cameras[static_cast<std::size_t>(k)].t_s);
    }
  }
  EXPECT_LT(fig.direction_p90_deg, 2.0);
  EXPECT_LT(fig.drift_per_100m, 0.01);
  EXPECT_EQ(fig.run.stats.map_losses, 0);
  vo.covisible_keyframes = -1;
  EXPECT_THROW(vo.validate(), std::invalid_argument);
}

// Vision-only rotation: essential5pt misses the targets (2 deg, 1 % per 100 m) and is
// fragile from one passage to the next, so it is measured over five and judged on the medians;
// the bounds sit just above what it measures, so that it cannot get worse unnoticed.
// docs/peers.md says why ("The sideways ambiguity"). Measured (seeds 21-61):
// - 2026-12-24 (session 15), a reversed map discarded while the GPS is valid (seed 41 alone
//   changes): p90 7.78, 1.68, 4.32, 3.25, 1.97 deg; drift 7.5, 0.5, 4.1, 3.1, 3.8 %; attitude drift
//   4.1, 0.2, 2.8, 5.3, 2.6 deg; medians 3.3 deg, 3.8 % and 2.8 deg; none points backwards.
// - 2026-12-24 (session 13), a thin full window waits for 0.5 deg of parallax: only seed 21
//   moved (drift 3.2 -> 7.5 %; it loses its young map in the GPS segment with or without the
//   rule); medians 3.3 deg, 3.8 % and 4.1 deg.
// - 2026-12-24, a young map adjusted, far points, 30 BA iterations: p90 7.8, 1.7, 178.3, 3.3,
//   2.0 deg; drift 3.2, 0.5, 24.3, 3.1, 3.8 % per 100 m; attitude drift over the outage 4.1, 0.2,
//   66.0, 5.3, 2.6 deg; medians 3.3 deg, 3.2 % and 4.1 deg.
// - 2026-12-23 (every keyframe of a young map held, 10 iterations): p90 17.9, 4.0, 177.9, 5.2,
//   3.7 deg; drift 1.2, 5.5, 173, 9.8, 13.6 %; medians 5.2 deg and 9.8 % (attitude 7.6 deg).
TEST(KeyframePeersEssential5pt, KeyframeDirectionsAndScaleOverFivePassages) {
  std::vector<double> p90, drift, rotation;
  int failed = 0;
  for (const std::uint64_t seed : {21, 31, 41, 51, 61}) {
    const PassageFigures fig = measurePassage(PeerMethod::kEssential5pt, seed);
    ASSERT_GE(fig.run.keyframes.size(), 20u) << "seed " << seed;
    p90.push_back(fig.direction_p90_deg);
    drift.push_back(fig.drift_per_100m);
    rotation.push_back(fig.rotation_drift_deg);
    failed += fig.direction_p90_deg > 90.0 ? 1 : 0;
    EXPECT_GT(fig.run.stats.map_points_created, 500u) << "seed " << seed;
  }
  std::sort(p90.begin(), p90.end());
  std::sort(drift.begin(), drift.end());
  std::sort(rotation.begin(), rotation.end());
  EXPECT_LT(p90[2], 4.0) << "median over five passages of the keyframe direction p90";
  EXPECT_LT(drift[2], 0.04) << "median over five passages of the scale drift per 100 m";
  EXPECT_LT(rotation[2], 3.5) << "median over five passages of the attitude drift over the outage (deg)";
  EXPECT_EQ(failed, 0) << "passages whose keyframes point the wrong way";
}

// A 25 % speed change 10 s into the outage (44 s passage): the map carries the scale and follows
// it; the last SOG reading, frozen, does not. Truth: 30 m before the change + 52.5 m after =
// 82.5 m; frozen SOG says 72 m (-13 %).
struct SpeedChangeRatios {
  double map = 0.0, sog = 0.0;  ///< outage distance over the truth's
};
SpeedChangeRatios speedChangeRatios(PeerMethod method, std::uint64_t seed) {
  auto opt = passage(seed);
  opt.duration_s = 44.0;
  opt.speed_change_at_s = 30.0;  // 10 s into the outage: +25 %
  const auto seq = synthetic::makeBankSequence(opt);
  const auto map = outageDistance(seq, runPeer(method, seq, PeerScale::kMap), opt.outage_start_s);
  const auto sog = outageDistance(seq, runPeer(method, seq, PeerScale::kSog), opt.outage_start_s);
  std::printf("%s seed %llu, speed change: map %.1f m, frozen SOG %.1f m, of %.1f m\n",
              method == PeerMethod::kEssential5pt ? "essential5pt" : "opengv2pt", static_cast<unsigned long long>(seed),
              map.estimated, sog.estimated, map.truth);
  return {map.estimated / map.truth, sog.estimated / sog.truth};
}

TEST(KeyframePeersOpengv2pt, FollowSpeedChangeInOutageWhereFrozenSogDoesNot) {
  const auto r = speedChangeRatios(PeerMethod::kOpengv2pt, 22);
  EXPECT_NEAR(r.map, 1.0, 0.02) << "map";
  EXPECT_LT(r.sog, 0.92) << "frozen sog";
}

// essential5pt on five passages, judged on the medians as its directions and scale above.
// Measured 2026-12-24 (session 15), outage distance over the truth's, seeds 22-62: map 0.985,
// 0.977, 1.045, 0.981, 0.987, frozen SOG 0.758, 0.733, 0.754, 0.771, 0.790. Before a reversed map
// was discarded while the GPS is valid, seeds 22 and 32 started reversed and curled (map 0.597 and
// 0.414, SOG 0.461 and 0.411): neither scale gives the distance then. Seeds 72, 82: map 0.978,
// 0.996 (opengv2pt: map 0.991-1.011, SOG 0.831-0.845 on seeds 22-82).
TEST(KeyframePeersEssential5pt, FollowSpeedChangeInOutageOverFivePassages) {
  std::vector<double> map, sog;
  int missed = 0;
  for (const std::uint64_t seed : {22, 32, 42, 52, 62}) {
    const auto r = speedChangeRatios(PeerMethod::kEssential5pt, seed);
    map.push_back(r.map);
    sog.push_back(r.sog);
    missed += std::abs(r.map - 1.0) > 0.10 ? 1 : 0;
  }
  std::sort(map.begin(), map.end());
  std::sort(sog.begin(), sog.end());
  EXPECT_NEAR(map[2], 1.0, 0.03) << "median over five passages, map";
  EXPECT_LT(sog[2], 0.92) << "median over five passages, frozen SOG";
  EXPECT_EQ(missed, 0) << "passages whose map misses the distance by more than 10 %";
}

// A camera that sees nothing for a second in the outage: the map is lost and a new one starts,
// whose unit is carried from the old map's speed (the median of its last keyframe steps). The
// distance over the whole outage must still be right. This guards the carry; on this clean
// passage the last step alone carries it too (106.3 m of 108.0, against 107.4 with the median):
// the median matters where the steps before a loss were degraded (bohetherick, docs/tamar.md).
TEST(KeyframePeersOpengv2pt, ANewMapAfterALossCarriesTheScale) {
  auto opt = passage(23);
  auto seq = synthetic::makeBankSequence(opt);
  for (std::size_t k = frameAt(seq, secondsToNs(32.0)); k < frameAt(seq, secondsToNs(33.0)); ++k) seq.tracks[k].clear();
  const PeerRun run = runPeer(PeerMethod::kOpengv2pt, seq);
  const auto d = outageDistance(seq, run, opt.outage_start_s);
  std::printf("a second without tracks: %d map losses, outage distance %.1f of %.1f m\n", run.stats.map_losses,
              d.estimated, d.truth);
  EXPECT_GE(run.stats.map_losses, 1);
  EXPECT_NEAR(d.estimated / d.truth, 1.0, 0.05) << d.estimated << " m of " << d.truth;
}

// The registration's weights (exp(-age / registration_time_constant_s)): a constant so short that
// the oldest keyframes' weights would underflow to zero still registers the map (they count for
// nothing, but are never refused as zero), and equal weights (0) still work.
TEST(KeyframePeersOpengv2pt, TheRegistrationsWeightsNeitherUnderflowNorMatterForAStraightMap) {
  const auto opt = passage(24);
  const auto seq = synthetic::makeBankSequence(opt);
  for (const double tau : {0.0, 1e-3, 3.0}) {
    const PeerRun run = runPeer(PeerMethod::kOpengv2pt, seq, PeerScale::kMap, {}, nullptr,
                                [&](PeerOptions& o) { o.registration_time_constant_s = tau; });
    const auto d = outageDistance(seq, run, opt.outage_start_s);
    std::printf("tau %.3f s: %zu registrations, outage distance %.1f of %.1f m\n", tau, run.stats.registrations,
                d.estimated, d.truth);
    EXPECT_GT(run.stats.registrations, 0U) << tau;
    EXPECT_TRUE(std::isfinite(d.estimated)) << tau;
    EXPECT_NEAR(d.estimated / d.truth, 1.0, 0.05) << tau << ": " << d.estimated << " m of " << d.truth;
  }
}

// A far, thin bank (120-250 m, a third of the points per metre): fewer map points are tracked than
// keyframe_min_map_inliers. Keyframing on that alone made one every other frame; the window then
// spans little more than a second of travel, too short to triangulate what enters, and the map's
// scale runs. With keyframe_weak_parallax_deg the thin map waits for some parallax.
struct ThinMapRun {
  int outage_keyframes = 0;
  double distance_ratio = 0.0;  ///< outage distance, estimated over true
  int map_losses = 0;
};

TEST(KeyframePeersOpengv2pt, AThinMapWaitsForParallaxBeforeAKeyframe) {
  // Measured 2026-12-24 (seeds 71-75), every other frame / with the rule: 360 / 36 outage
  // keyframes, 40-49 / 102-113 map points, outage distance 29-66 / 105-110 m of 108 m.
  for (const std::uint64_t seed : {71, 72, 73}) {
    auto opt = passage(seed);
    opt.bank_min_m = 120.0;
    opt.bank_max_m = 250.0;
    opt.bank_points_per_m = 0.8;
    const auto seq = synthetic::makeBankSequence(opt);
    auto measure = [&](double weak_deg) {
      KeyframeVoOptions vo;
      vo.keyframe_weak_parallax_deg = weak_deg;
      const PeerRun run = runPeer(PeerMethod::kOpengv2pt, seq, PeerScale::kMap, vo);
      const auto d = outageDistance(seq, run, opt.outage_start_s);
      int in_outage = 0;
      for (const auto& kf : run.keyframes) in_outage += nsToSeconds(kf.t_ns) >= opt.outage_start_s ? 1 : 0;
      std::printf("seed %llu, keyframe_weak_parallax_deg %.1f: %d outage keyframes, %zu map points, outage distance %.1f of %.1f m\n",
                  static_cast<unsigned long long>(seed), weak_deg, in_outage, run.stats.map_points, d.estimated, d.truth);
      return ThinMapRun{in_outage, d.estimated / d.truth, run.stats.map_losses};
    };
    const ThinMapRun every = measure(0.0);
    const ThinMapRun rule = measure(KeyframeVoOptions{}.keyframe_weak_parallax_deg);
    const double outage_s = opt.duration_s - opt.outage_start_s;
    EXPECT_GT(every.outage_keyframes, 1.5 * rule.outage_keyframes) << "seed " << seed << ": the passage no longer thins the map";
    EXPECT_LE(rule.outage_keyframes, 2.0 * outage_s) << "seed " << seed;
    EXPECT_NEAR(rule.distance_ratio, 1.0, 0.05) << "seed " << seed << ": outage distance over the truth's";
    EXPECT_EQ(rule.map_losses, 0) << "seed " << seed;
  }
}

TEST(KeyframePeersOptions, RejectBadValues) {
  PeerOptions o;
  o.vo.window_keyframes = 2;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = PeerOptions{};
  o.vo.bundle_adjustment.huber_px = 0.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = PeerOptions{};
  o.vo.keyframe_weak_parallax_deg = -0.1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.vo.keyframe_weak_parallax_deg = std::nan("");
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = PeerOptions{};
  o.registration_max_attitude_error_deg = 0.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.registration_max_attitude_error_deg = 181.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = PeerOptions{};
  o.registration_time_constant_s = -1.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.registration_time_constant_s = std::nan("");
  EXPECT_THROW(o.validate(), std::invalid_argument);
  EXPECT_THROW(peerScaleFromString("gps"), std::invalid_argument);
  EXPECT_EQ(peerScaleFromString("sog"), PeerScale::kSog);
}

// tamar's gauge (position priors from the GPS track, opengv2pt's pipeline otherwise): while the
// newest keyframe has a prior (the GPS is valid) the priors hold the gauge and no keyframe is
// held; from the first keyframe without one the oldest fixed_keyframes are held, even while a few
// window keyframes still have priors (those span too little to hold the scale: docs/tamar.md,
// "The scale at the loss of the GPS").
TEST(KeyframePeersOpengv2pt, PriorsHoldTheGaugeOnlyWhileTheNewestKeyframeHasOne) {
  auto opt = passage(25);
  opt.duration_s = 40.0;
  const auto seq = synthetic::makeBankSequence(opt);
  KeyframeVoOptions o;
  o.setFocal(seq.camera.fx_px);
  o.position_prior_sigma_m = 0.5;
  KeyframeVo vo(PeerMethod::kOpengv2pt, o);
  std::size_t keyframes = 0;
  int during_gps = 0, transition = 0, outage = 0;
  for (std::size_t k = 0; k < seq.frame_t_ns.size(); ++k) {
    const bool gps = nsToSeconds(seq.frame_t_ns[k]) < opt.outage_start_s;
    std::optional<Eigen::Vector3d> p;
    if (gps) p = seq.T_world_cam[k].translation();
    vo.track(seq.frame_t_ns[k], seq.tracks[k], seq.T_world_cam[k].linear(), p, p);
    if (vo.keyframes().size() == keyframes) continue;
    keyframes = vo.keyframes().size();
    const auto& cams = vo.lastWindow().cameras;
    if (cams.size() < static_cast<std::size_t>(o.window_keyframes)) continue;  // a young map
    int priors = 0, held = 0;
    for (const auto& c : cams) {
      priors += c.p_prior.has_value();
      held += c.fixed;
    }
    for (int i = 0; i < held; ++i) EXPECT_TRUE(cams[static_cast<std::size_t>(i)].fixed) << "the held are the oldest";
    if (cams.back().p_prior) {
      EXPECT_EQ(held, 0) << "keyframe " << keyframes << ": GPS valid, the priors hold the gauge";
      ++during_gps;
    } else {
      EXPECT_EQ(held, o.bundle_adjustment.fixed_keyframes) << "keyframe " << keyframes << " (" << priors << " priors left)";
      transition += priors >= 2;
      outage += priors == 0;
    }
  }
  EXPECT_GT(during_gps, 5);
  EXPECT_GT(transition, 3);  // windows with priors left at their old end
  EXPECT_GT(outage, 5);
}

// The map must be upright: the registration fits scale, yaw and a horizontal offset, taking the
// map's x-y plane as level. essential5pt, which needs no attitude to track, once started its map on
// the very first frame, before the front end had one, in that camera's frame (y down): the
// registration then dropped the motion toward the bank and the track never turned (halton_quay
// seed 4242: 890 % of the outage distance; 12 % once the map waited).
TEST(KeyframePeersEssential5pt, StartsItsMapOnlyOnceTheFrontEndHasAnAttitude) {
  auto opt = passage(24);
  opt.duration_s = 6.0;
  const auto seq = synthetic::makeBankSequence(opt);
  KeyframeVoOptions o;
  o.setFocal(seq.camera.fx_px);
  KeyframeVo vo(PeerMethod::kEssential5pt, o);
  const std::size_t first_with_attitude = 15;
  for (std::size_t k = 0; k < seq.frame_t_ns.size(); ++k) {
    std::optional<Eigen::Matrix3d> R;
    if (k >= first_with_attitude) R = seq.T_world_cam[k].linear();
    const VoResult r = vo.track(seq.frame_t_ns[k], seq.tracks[k], R, std::nullopt);
    if (k < first_with_attitude) {
      EXPECT_EQ(r.status, TrackingStatus::kInitialising) << "frame " << k;
    }
  }
  ASSERT_GE(vo.keyframes().size(), 2u);
  const KeyframeRecord& kf0 = vo.keyframes().front();
  EXPECT_EQ(kf0.t_ns, seq.frame_t_ns[first_with_attitude]);
  // The first keyframe is never adjusted (held): the map's axes are the world's.
  EXPECT_LT((kf0.pose.R_map_cam - seq.T_world_cam[first_with_attitude].linear()).norm(), 1e-9);
}

// The depth-reversed twin: on this passage (seed 41) essential5pt's two-view start takes a
// backward step while yawing, with near and far points swapped. That map is consistent with the
// images, keeps yawing ~2 deg/s, and registers to the straight GPS track with a yaw of ~180 deg:
// without the check its attitude at the loss of the GPS is 155 deg off, its keyframes point
// backwards (direction p90 178.7 deg) and it ends 37 m short of a 108 m outage (measured
// 2026-12-24, session 15). Checked against the front end's attitude at each registration, the
// map is discarded while the GPS is valid and a new one started.
TEST(KeyframePeersEssential5pt, AReversedMapIsDiscardedWhileGpsIsValid) {
  const auto opt = passage(41);
  const auto seq = synthetic::makeBankSequence(opt);
  const std::size_t k = frameAt(seq, secondsToNs(opt.outage_start_s + 2.0));
  auto attitudeErrorDeg = [&](const PeerRun& run) {
    const Eigen::Matrix3d E = run.poses[k].T_world_cam.linear() * seq.T_world_cam[k].linear().transpose();
    return Eigen::AngleAxisd(E).angle() * 180.0 / M_PI;
  };
  const PeerRun checked = runPeer(PeerMethod::kEssential5pt, seq);
  const PeerRun unchecked = runPeer(PeerMethod::kEssential5pt, seq, PeerScale::kMap, {}, nullptr,
                                    [](PeerOptions& o) { o.registration_max_attitude_error_deg = 180.0; });
  std::printf("attitude error 2 s into the outage: %.1f deg checked (%d maps discarded), %.1f deg unchecked\n",
              attitudeErrorDeg(checked), checked.stats.maps_discarded, attitudeErrorDeg(unchecked));
  EXPECT_EQ(unchecked.stats.maps_discarded, 0);
  EXPECT_GT(attitudeErrorDeg(unchecked), 90.0) << "the passage no longer starts reversed";
  EXPECT_GE(checked.stats.maps_discarded, 1);
  // A discarded map is not a lost one, though it starts a new epoch too.
  ASSERT_FALSE(checked.keyframes.empty());
  EXPECT_EQ(checked.stats.map_losses + checked.stats.maps_discarded, checked.keyframes.back().epoch);
  EXPECT_LT(attitudeErrorDeg(checked), 10.0);
  const auto d = outageDistance(seq, checked, opt.outage_start_s);
  EXPECT_NEAR(d.estimated / d.truth, 1.0, 0.15) << d.estimated << " m of " << d.truth;
}

// A young map's two-view start is adjusted. Until the window held more keyframes than
// fixed_keyframes (4), every keyframe was held, so the essential matrix's yaw error (a yaw moves
// points along the epipolar lines of a sideways motion, where it cannot see them) stayed in the
// map for good: 2 deg a keyframe on this passage, 6.1 deg by the fourth. Now only the first is
// held, and the second holds the scale. Far points (hills at 2-5 km) enter the adjustment of
// essential5pt, which adjusts rotations, and not that of opengv2pt, which holds the gyro's.
TEST(KeyframePeersEssential5pt, AYoungMapAdjustsItsTwoViewStart) {
  const auto seq = synthetic::makeBankSequence(passage(31));
  KeyframeVo::WindowProblem window;
  const PeerRun run = runPeer(PeerMethod::kEssential5pt, seq, PeerScale::kMap, {}, &window);
  const auto& kfs = run.keyframes;
  ASSERT_GE(kfs.size(), 10u);
  auto attitudeError = [&](std::size_t i) {  // relative to the first keyframe's (deg)
    auto err = [&](std::size_t k) {
      return Eigen::Matrix3d(kfs[k].pose.R_map_cam * seq.T_world_cam[frameAt(seq, kfs[k].t_ns)].linear().transpose());
    };
    return Eigen::AngleAxisd(err(i) * err(0).transpose()).angle() * 180.0 / M_PI;
  };
  std::printf("attitude error of keyframes 1-4 against the first: %.2f %.2f %.2f %.2f deg\n", attitudeError(1),
              attitudeError(2), attitudeError(3), attitudeError(4));
  EXPECT_LT(attitudeError(3), 1.5);
  EXPECT_GT(window.far.points.size(), 0u);
  EXPECT_GT(window.far.observations.size(), 0u);
  KeyframeVo::WindowProblem ogv;
  runPeer(PeerMethod::kOpengv2pt, seq, PeerScale::kMap, {}, &ogv);
  EXPECT_EQ(ogv.far.points.size(), 0u);
  // The gauge of a young window (3 keyframes, 4 held by default): essential5pt holds only the
  // first and the scale by a coordinate of the second; opengv2pt, whose rotations are the gyro's,
  // holds them all (one held coordinate let its map after a loss grow 93-fold on a rendered run).
  auto young = passage(31);
  young.duration_s = 2.6;
  const auto short_seq = synthetic::makeBankSequence(young);
  KeyframeVo::WindowProblem e5_young, ogv_young;
  runPeer(PeerMethod::kEssential5pt, short_seq, PeerScale::kMap, {}, &e5_young);
  runPeer(PeerMethod::kOpengv2pt, short_seq, PeerScale::kMap, {}, &ogv_young);
  ASSERT_GE(e5_young.cameras.size(), 2u);
  ASSERT_LE(e5_young.cameras.size(), 4u);
  EXPECT_TRUE(e5_young.cameras[0].fixed);
  for (std::size_t k = 1; k < e5_young.cameras.size(); ++k) EXPECT_FALSE(e5_young.cameras[k].fixed) << "camera " << k;
  EXPECT_GE(e5_young.cameras[1].fixed_coordinate, 0);
  ASSERT_GE(ogv_young.cameras.size(), 2u);
  ASSERT_LE(ogv_young.cameras.size(), 4u);
  for (const auto& c : ogv_young.cameras) EXPECT_TRUE(c.fixed);
  KeyframeVoOptions off;
  off.far_points = false;
  KeyframeVo::WindowProblem none;
  runPeer(PeerMethod::kEssential5pt, seq, PeerScale::kMap, off, &none);
  EXPECT_EQ(none.far.points.size(), 0u);
}

TEST(KeyframePeersDeterminism, SameInputSameTrajectory) {
  auto opt = passage(23);
  opt.duration_s = 14.0;
  opt.outage_start_s = 8.0;
  const auto seq = synthetic::makeBankSequence(opt);
  for (const auto m : {PeerMethod::kEssential5pt, PeerMethod::kOpengv2pt}) {
    const PeerRun a = runPeer(m, seq), b = runPeer(m, seq);
    ASSERT_EQ(a.poses.size(), b.poses.size());
    for (std::size_t i = 0; i < a.poses.size(); ++i)
      ASSERT_EQ(a.poses[i].T_world_cam.matrix(), b.poses[i].T_world_cam.matrix()) << "frame " << i;
  }
}

}  // namespace
}  // namespace tamar::peers
