// The keyframe peers end to end on a synthetic river passage in the scenarios' regime (a bank at
// 25-150 m, 0.15 m per frame, wave rotation, 0.5 px noise, breaking and drifting tracks): the
// whole PeerOdometry after the tracker, fed IMU, GPS and tracks in time order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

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

PeerRun runPeer(PeerMethod method, const synthetic::BankSequence& seq, PeerScale scale = PeerScale::kMap) {
  PeerOptions o;
  o.camera = seq.camera;
  o.front_end.orientation.R_cam_imu = seq.R_cam_imu;
  o.scale = scale;
  if (const char* e = std::getenv("PEER_WIN")) o.vo.window_keyframes = std::atoi(e);
  if (const char* e = std::getenv("PEER_IT")) o.vo.bundle_adjustment.max_iterations = std::atoi(e);
  if (const char* e = std::getenv("PEER_KFMAX")) o.vo.keyframe_max_frames = std::atoi(e);
  if (const char* e = std::getenv("PEER_KFPAR")) o.vo.keyframe_parallax_deg = std::atof(e);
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
  if (std::getenv("PEER_DIAG")) {
    const auto& kfs = peer.vo().keyframes();
    std::printf("losses %d scale %.4f kfs %zu pts %zu\n", run.stats.map_losses, run.stats.scale, kfs.size(), run.stats.map_points_created);
    for (const auto& [k, v] : run.stats.vo_statuses) std::printf("  %s %d\n", k.c_str(), v);
    for (std::size_t i = 1; i < kfs.size(); ++i) {
      const auto ia = frameAt(seq, kfs[i-1].t_ns), ib = frameAt(seq, kfs[i].t_ns);
      const double est = (kfs[i].pose.p_cam_in_map - kfs[i-1].pose.p_cam_in_map).norm() * run.stats.scale;
      const double tru = (seq.T_world_cam[ib].translation() - seq.T_world_cam[ia].translation()).norm();
      std::printf("kf %zu t %.2f ep %d frames %zu ratio %.4f\n", i, nsToSeconds(kfs[i].t_ns), kfs[i].epoch, ib - ia, est / tru);
    }
  }
  run.keyframes = peer.vo().keyframes();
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

class KeyframePeers : public ::testing::TestWithParam<PeerMethod> {};

TEST_P(KeyframePeers, KeyframeDirectionsAndScaleHoldWithoutGps) {
  const auto opt = passage(21);
  const auto seq = synthetic::makeBankSequence(opt);
  const PeerRun run = runPeer(GetParam(), seq);
  ASSERT_GE(run.keyframes.size(), 20u);
  // Keyframe-to-keyframe direction in the first keyframe's camera frame, against the truth's.
  std::vector<double> err_deg;
  for (std::size_t i = 0; i + 1 < run.keyframes.size(); ++i) {
    const auto& a = run.keyframes[i];
    const auto& b = run.keyframes[i + 1];
    if (a.epoch != b.epoch) continue;
    const auto& Ta = seq.T_world_cam[frameAt(seq, a.t_ns)];
    const auto& Tb = seq.T_world_cam[frameAt(seq, b.t_ns)];
    const Eigen::Vector3d est = a.pose.R_map_cam.transpose() * (b.pose.p_cam_in_map - a.pose.p_cam_in_map);
    const Eigen::Vector3d tru = Ta.linear().transpose() * (Tb.translation() - Ta.translation());
    err_deg.push_back(std::acos(std::clamp(est.normalized().dot(tru.normalized()), -1.0, 1.0)) * 180.0 / M_PI);
  }
  std::sort(err_deg.begin(), err_deg.end());
  ASSERT_FALSE(err_deg.empty());
  const double p90 = err_deg[static_cast<std::size_t>(0.9 * static_cast<double>(err_deg.size() - 1))];
  EXPECT_LT(p90, 2.0) << "90th percentile of " << err_deg.size() << " keyframe directions";
  // Scale: the outage distance (108 m) within 1 %, carried by the map alone.
  const auto d = outageDistance(seq, run, opt.outage_start_s);
  EXPECT_NEAR(d.estimated / d.truth, 1.0, 0.01) << "estimated " << d.estimated << " m, true " << d.truth << " m";
  EXPECT_EQ(run.stats.map_losses, 0);
  const int bad = run.stats.vo_statuses.count("degraded") ? run.stats.vo_statuses.at("degraded") : 0;
  EXPECT_LT(bad, static_cast<int>(seq.frame_t_ns.size()) / 20);
  EXPECT_GT(run.stats.map_points_created, 500u);
}

TEST_P(KeyframePeers, FollowSpeedChangeInOutageWhereFrozenSogDoesNot) {
  auto opt = passage(22);
  opt.duration_s = 44.0;
  opt.speed_change_at_s = 30.0;  // 10 s into the outage: +25 %
  const auto seq = synthetic::makeBankSequence(opt);
  const auto map = outageDistance(seq, runPeer(GetParam(), seq, PeerScale::kMap), opt.outage_start_s);
  const auto sog = outageDistance(seq, runPeer(GetParam(), seq, PeerScale::kSog), opt.outage_start_s);
  // Truth: 30 m before the change + 52.5 m after = 82.5 m; frozen SOG says 72 m (-13 %).
  EXPECT_NEAR(map.estimated / map.truth, 1.0, 0.02) << "map: " << map.estimated << " m of " << map.truth;
  EXPECT_LT(sog.estimated / sog.truth, 0.92) << "sog: " << sog.estimated << " m of " << sog.truth;
}

INSTANTIATE_TEST_SUITE_P(Methods, KeyframePeers,
                         ::testing::Values(PeerMethod::kEssential5pt, PeerMethod::kOpengv2pt),
                         [](const auto& info) {
                           return info.param == PeerMethod::kEssential5pt ? "essential5pt" : "opengv2pt";
                         });

TEST(KeyframePeersOptions, RejectBadValues) {
  PeerOptions o;
  o.vo.window_keyframes = 2;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = PeerOptions{};
  o.vo.bundle_adjustment.huber_px = 0.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  EXPECT_THROW(peerScaleFromString("gps"), std::invalid_argument);
  EXPECT_EQ(peerScaleFromString("sog"), PeerScale::kSog);
}

TEST(KeyframePeersDeterminism, SameInputSameTrajectory) {
  auto opt = passage(23);
  opt.duration_s = 24.0;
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
