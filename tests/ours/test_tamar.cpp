// `tamar` end to end on a synthetic river passage in the scenarios' regime (a bank at 25-150 m,
// 0.15 m per frame, wave rotation, 0.5 px noise, breaking and drifting tracks), fed IMU, GPS and
// tracks in time order, with dead reckoning beside it on the same streams.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "tamar/estimator/dead_reckoning.hpp"
#include "tamar/ours/tamar_odometry.hpp"
#include "tamar/synthetic/bank_sequence.hpp"

namespace tamar::ours {
namespace {

struct Sailed {
  std::vector<PoseEstimate> tamar, dr;
  TamarStats stats;
};

Sailed sail(const synthetic::BankSequence& seq, TamarOptions o = {}) {
  o.camera = seq.camera;
  o.front_end.orientation.R_cam_imu = seq.R_cam_imu;
  TamarOdometry est(o);
  DeadReckoningOptions d;
  d.front_end = o.front_end;
  DeadReckoning dr(d);
  const cv::Mat image(8, 8, CV_8UC1, cv::Scalar(0));
  std::size_t i_imu = 0, i_gps = 0;
  Sailed run;
  for (std::size_t k = 0; k < seq.frame_t_ns.size(); ++k) {
    const TimeNs t = seq.frame_t_ns[k];
    while (i_imu < seq.imu.size() && seq.imu[i_imu].t_ns <= t) {
      est.addImu(seq.imu[i_imu]);
      dr.addImu(seq.imu[i_imu++]);
    }
    while (i_gps < seq.gps.size() && seq.gps[i_gps].t_ns <= t) {
      est.addGps(seq.gps[i_gps], seq.gps_p_in_world[i_gps]);
      dr.addGps(seq.gps[i_gps], seq.gps_p_in_world[i_gps]);
      ++i_gps;
    }
    run.tamar.push_back(est.addTracks(t, seq.tracks[k]));
    CameraFrame f;
    f.t_ns = t;
    f.image = image;
    run.dr.push_back(dr.addFrame(f));
  }
  run.stats = est.stats();
  return run;
}

std::size_t frameAt(const synthetic::BankSequence& seq, double t_s) {
  return static_cast<std::size_t>(std::lower_bound(seq.frame_t_ns.begin(), seq.frame_t_ns.end(), secondsToNs(t_s)) -
                                  seq.frame_t_ns.begin());
}

void printDrift(const synthetic::BankSequence& seq, const std::vector<PoseEstimate>& p, std::size_t a, const char* what) {
  for (double f : {0.25, 0.5, 0.75, 1.0}) {
    const std::size_t k = a + static_cast<std::size_t>(f * static_cast<double>(p.size() - 1 - a));
    const Eigen::Vector2d dE = (p[k].T_world_cam.translation() - p[a].T_world_cam.translation()).head<2>();
    const Eigen::Vector2d dT = (seq.T_world_cam[k].translation() - seq.T_world_cam[a].translation()).head<2>();
    std::printf("%s f%.2f scale %.4f dir %+.2f deg start-err %.2f\n", what, f, dE.norm() / dT.norm(),
                (std::atan2(dE.y(), dE.x()) - std::atan2(dT.y(), dT.x())) * 180 / M_PI,
                (p[a].T_world_cam.translation() - seq.T_world_cam[a].translation()).head<2>().norm());
  }
}

double finalError(const synthetic::BankSequence& seq, const std::vector<PoseEstimate>& p) {
  return (p.back().T_world_cam.translation() - seq.T_world_cam.back().translation()).head<2>().norm();
}

synthetic::BankSequenceOptions passage(std::uint64_t seed) {
  synthetic::BankSequenceOptions o;
  o.duration_s = 56.0;  // 20 s of GPS (60 m), then a ~125 m outage
  o.outage_start_s = 20.0;
  o.seed = seed;
  return o;
}

// The test: a 10 deg change of crab and a 25 % change of speed in the outage. Dead
// reckoning freezes both and misses by what freezing them costs; tamar follows them from the map.
TEST(Tamar, FollowsCrabAndSpeedChangesThatDeadReckoningFreezes) {
  auto opt = passage(31);
  opt.speed_change_at_s = 25.0;  // 5 s into the outage
  opt.speed_change_factor = 1.25;
  opt.crab_change_deg = -10.0;   // away from the bank
  const auto seq = synthetic::makeBankSequence(opt);
  const Sailed run = sail(seq);
  const std::size_t a = frameAt(seq, opt.outage_start_s);
  const double outage_m =
      (seq.T_world_cam.back().translation() - seq.T_world_cam[a].translation()).head<2>().norm();
  // What freezing speed and course costs: the distance after the change at the old speed and
  // course against the truth (the law of cosines; the 5 s before it are sailed as before).
  const double after_s = opt.duration_s - opt.speed_change_at_s - 1.0 / opt.frame_rate_hz;
  const double s_true = opt.speed_mps * opt.speed_change_factor * after_s, s_dr = opt.speed_mps * after_s;
  const double c = opt.crab_change_deg * M_PI / 180.0;
  const double expected_dr_miss = std::sqrt(s_true * s_true + s_dr * s_dr - 2.0 * s_true * s_dr * std::cos(c));
  const double dr_err = finalError(seq, run.dr), tamar_err = finalError(seq, run.tamar);
  RecordProperty("outage_m", std::to_string(outage_m));
  RecordProperty("dr_final_m", std::to_string(dr_err));
  RecordProperty("tamar_final_m", std::to_string(tamar_err));
  std::printf("outage %.1f m: deadreckoning %.2f m (expected %.2f m), tamar %.2f m (%.2f %%)\n", outage_m, dr_err,
              expected_dr_miss, tamar_err, 100.0 * tamar_err / outage_m);
  printDrift(seq, run.tamar, a, "tamar");
  EXPECT_NEAR(dr_err, expected_dr_miss, 0.15 * expected_dr_miss);  // the world did what it was set to
  EXPECT_LT(tamar_err, 0.02 * outage_m);
  EXPECT_LT(tamar_err, 0.4 * dr_err);
  // Every outage frame was tracked by the map, and the images carried the estimate.
  EXPECT_EQ(run.stats.outage_frames, run.stats.outage_frames_from_map);
  EXPECT_GT(run.stats.budget_keyframes, 10u);
  EXPECT_GT(run.stats.along_images_share, 0.5);
  EXPECT_GT(run.stats.cross_images_share, 0.5);
  EXPECT_EQ(run.stats.heading_images_share, 0.0);  // the gyro's
}

TEST(Tamar, StillWaterNoWorseThanDeadReckoning) {
  const auto seq = synthetic::makeBankSequence(passage(32));  // constant speed and course
  const Sailed run = sail(seq);
  const std::size_t a = frameAt(seq, 20.0);
  const double outage_m =
      (seq.T_world_cam.back().translation() - seq.T_world_cam[a].translation()).head<2>().norm();
  const double dr_err = finalError(seq, run.dr), tamar_err = finalError(seq, run.tamar);
  printDrift(seq, run.tamar, a, "tamar");
  std::printf("still: outage %.1f m: deadreckoning %.2f m, tamar %.2f m\n", outage_m, dr_err, tamar_err);
  EXPECT_LT(tamar_err, 0.02 * outage_m);
  EXPECT_LT(tamar_err, dr_err + 0.01 * outage_m);
}

// The gyro-bias state (off by default, docs/tamar.md "The gyro-bias state"): five passages, each
// sailed with a bias-free gyro and with a 5e-4 rad/s yaw bias (the figure; no still start
// to measure it), the same images. Judged on the medians over the five (one passage is not enough:
// the state's answer varies from one to the next). With far points in the adjustment (the hills:
// a visual compass), the state no longer invents a bias where there is none, and the attitude
// it leaves is about half the gyro's error. Measured (seeds 34-38, 2026-12-24 evening, with the front end's
// roll and pitch held to gravity; before it, that morning, in brackets):
// - estimated with the bias (camera y, true -5e-4): -1.94, -5.03, +2.88, -3.73, -2.37e-4 (-2.16,
//   -5.23, +1.17, -4.62, -2.15e-4), so the "within 20 %" holds on 1 of 5 (seed 35; 2 of 5
//   before, 35 and 37);
// - estimated without: -5.4e-5, 1.7e-5, 1.6e-4, -3.8e-5, -5.3e-6 (before far points: 5.9e-4,
//   7.9e-4, -1.9e-4, 2.1e-4, -4.6e-5, the images' own error taken for a bias);
// - final attitude error, with the state / the gyro alone: 4.7e-3 / 1.02e-2, 9.0e-4 / 1.04e-2,
//   2.3e-2 / 1.5e-2, 1.2e-3 / 1.02e-2, 9.0e-3 / 1.45e-2 rad.
TEST(Tamar, GyroBiasStateFollowsAYawBias) {
  TamarOptions on;
  on.vo.bundle_adjustment.gyro_noise_rad_per_sqrt_s = 1e-6;  // the gyro's relative rotations kept
  on.vo.bundle_adjustment.gyro_bias_sigma_radps = 1e-3;
  auto attitudeError = [](const synthetic::BankSequence& seq, const std::vector<PoseEstimate>& p) {
    return Eigen::AngleAxisd(seq.T_world_cam.back().linear().transpose() * p.back().T_world_cam.linear()).angle();
  };
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::vector<double> err_biased, err_clean, att_state, att_gyro;
  int within_20pct = 0;
  for (const std::uint64_t seed : {34, 35, 36, 37, 38}) {
    auto opt = passage(seed);
    opt.duration_s = 30.0;
    const auto clean = synthetic::makeBankSequence(opt);
    opt.gyro_bias_radps = Eigen::Vector3d(0.0, 0.0, 5e-4);  // IMU z is up: a yaw bias
    const auto biased = synthetic::makeBankSequence(opt);
    const Eigen::Vector3d b_cam = biased.R_cam_imu * opt.gyro_bias_radps;
    const Sailed run0 = sail(clean, on), run1 = sail(biased, on), gyro_only = sail(biased);
    const Eigen::Vector3d b0 = run0.stats.gyro_bias_cam_radps, b1 = run1.stats.gyro_bias_cam_radps;
    err_biased.push_back((b1 - b_cam).norm() / b_cam.norm());
    err_clean.push_back(b0.norm() / b_cam.norm());
    within_20pct += err_biased.back() <= 0.2 ? 1 : 0;
    att_state.push_back(attitudeError(biased, run1.tamar));
    att_gyro.push_back(attitudeError(biased, gyro_only.tamar));
    std::printf("seed %llu: bias %.2e rad/s (camera y %.2e): estimated %.2e with the bias, %.2e without; attitude "
                "error %.2e rad with the state, %.2e with the gyro alone\n",
                static_cast<unsigned long long>(seed), b_cam.norm(), b_cam.y(), b1.y(), b0.y(), att_state.back(),
                att_gyro.back());
  }
  EXPECT_LT(median(err_clean), 0.2) << "no bias: the state must not invent one (median over five, of the bias)";
  EXPECT_LT(median(err_biased), 0.7) << "with the bias: median error of the estimate, of the bias";
  EXPECT_GE(within_20pct, 1);
  EXPECT_LT(median(att_state), 0.6 * median(att_gyro));
}

TEST(Tamar, SameInputSameTrajectory) {
  const auto seq = synthetic::makeBankSequence(passage(33));
  const Sailed a = sail(seq), b = sail(seq);
  ASSERT_EQ(a.tamar.size(), b.tamar.size());
  for (std::size_t i = 0; i < a.tamar.size(); ++i)
    ASSERT_EQ(a.tamar[i].T_world_cam.matrix(), b.tamar[i].T_world_cam.matrix()) << "frame " << i;
}

TEST(Tamar, RejectsBadOptionsAndOutOfOrderFrames) {
  TamarOptions o;
  o.vo.position_prior_sigma_m = 0.0;
  EXPECT_THROW(TamarOdometry{o}, std::invalid_argument);
  o = TamarOptions{};
  o.vo.bundle_adjustment.accel_sigma_mps2 = -1.0;
  EXPECT_THROW(TamarOdometry{o}, std::invalid_argument);
  o = TamarOptions{};
  o.registration_min_keyframes = 2;
  EXPECT_THROW(TamarOdometry{o}, std::invalid_argument);
  TamarOdometry est;
  EXPECT_EQ(est.name(), "tamar");
  est.addTracks(secondsToNs(1.0), {});
  EXPECT_EQ(est.addTracks(secondsToNs(0.5), {}).status, TrackingStatus::kLost);
  CameraFrame wrong;
  wrong.t_ns = secondsToNs(2.0);
  wrong.image = cv::Mat(8, 8, CV_8UC1, cv::Scalar(0));  // not the camera's size
  EXPECT_EQ(est.addFrame(wrong).status, TrackingStatus::kLost);
}

}  // namespace
}  // namespace tamar::ours
