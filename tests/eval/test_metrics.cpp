// Umeyama alignment, association, ATE, RPE/drift and the unaligned error against truth, on
// synthetic trajectories with known answers.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "tamar/eval/metrics.hpp"

namespace tamar::eval {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// A 3D trajectory at 10 Hz with orientations along the path, 60 s, ~200 m.
Trajectory helix(std::size_t n = 600, TimeNs dt_ns = 100'000'000) {
  Trajectory t;
  t.source = "helix";
  for (std::size_t k = 0; k < n; ++k) {
    const double s = static_cast<double>(k) * 0.05;
    StampedPose p;
    p.t_ns = static_cast<TimeNs>(k) * dt_ns;
    p.p_body_in_world_m = {20.0 * std::cos(s), 15.0 * std::sin(s), 0.2 * s};
    p.q_world_body = Eigen::Quaterniond(Eigen::AngleAxisd(s + kPi / 2, Eigen::Vector3d::UnitZ()) *
                                        Eigen::AngleAxisd(0.1 * std::sin(3 * s), Eigen::Vector3d::UnitX()));
    t.poses.push_back(p);
  }
  return t;
}

Trajectory transformed(const Trajectory& t, const Eigen::Matrix3d& R, const Eigen::Vector3d& tr, double scale) {
  Trajectory o = t;
  o.source = "transformed";
  for (auto& p : o.poses) {
    p.p_body_in_world_m = scale * (R * p.p_body_in_world_m) + tr;
    p.q_world_body = Eigen::Quaterniond(R * p.q_world_body.toRotationMatrix());
  }
  return o;
}

Eigen::Matrix3d randomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> nd(0.0, 1.0);
  Eigen::Quaterniond q(nd(rng), nd(rng), nd(rng), nd(rng));
  return q.normalized().toRotationMatrix();
}

TEST(EvalUmeyama, RecoversKnownSe3AndSim3) {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> shift(-500.0, 500.0), scale(0.2, 5.0);
  const auto ref = helix();
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Matrix3d R = randomRotation(rng);
    const Eigen::Vector3d t(shift(rng), shift(rng), shift(rng));
    const double s = scale(rng);
    // est = T^-1(ref): aligning est onto ref must give T back.
    const auto est_se3 = transformed(ref, R.transpose(), -(R.transpose() * t), 1.0);
    const auto a = alignUmeyama(positions(est_se3), positions(ref), Alignment::kSe3);
    EXPECT_LT((a.R_ref_est - R).norm(), 1e-9);
    EXPECT_LT((a.t_ref_est_m - t).norm(), 1e-7);
    EXPECT_EQ(a.scale, 1.0);
    const auto est_sim3 = transformed(ref, R.transpose(), -(R.transpose() * t) / s, 1.0 / s);
    const auto b = alignUmeyama(positions(est_sim3), positions(ref), Alignment::kSim3);
    EXPECT_NEAR(b.scale, s, 1e-9 * s);
    EXPECT_LT((b.R_ref_est - R).norm(), 1e-9);
    EXPECT_LT((b.t_ref_est_m - t).norm(), 1e-7);
    AteOptions o;
    o.alignment = Alignment::kSim3;
    const auto ate = evaluateAte(ref, est_sim3, o);
    EXPECT_LT(ate.stats.max, 1e-7);
    ASSERT_TRUE(ate.rotation_deg.has_value());
    EXPECT_LT(ate.rotation_deg->max, 1e-5);
    // SE(3) cannot absorb a scale: the error is then large.
    o.alignment = Alignment::kSe3;
    if (std::abs(s - 1.0) > 0.1) {
      EXPECT_GT(evaluateAte(ref, est_sim3, o).stats.rmse, 0.5);
    }
  }
  EXPECT_THROW(alignUmeyama(Eigen::Matrix3Xd(3, 2), Eigen::Matrix3Xd(3, 2), Alignment::kSe3), std::invalid_argument);
}

TEST(EvalAssociation, MatchesWithinToleranceAndCountsTheRest) {
  const auto ref = helix(600, 5'000'000);  // 200 Hz, 3 s
  Trajectory est;
  est.source = "est";
  // 20 Hz, with a 1 ms stamp jitter, and 10 poses past the end of the reference.
  for (int k = 0; k < 70; ++k) {
    StampedPose p;
    p.t_ns = static_cast<TimeNs>(k) * 50'000'000 + (k % 2 == 0 ? 1'000'000 : -1'000'000) + 2'000'000 +
             (k >= 60 ? 100'000'000 : 0);
    est.poses.push_back(p);
  }
  AssociationOptions o;  // 0.01 s
  const auto a = associate(ref, est, o);
  EXPECT_FALSE(a.by_index);
  ASSERT_EQ(a.ref_index.size(), a.est_index.size());
  EXPECT_EQ(a.unmatched, 10u);
  for (std::size_t k = 0; k < a.ref_index.size(); ++k) {
    const TimeNs d = std::abs(ref.poses[a.ref_index[k]].t_ns - est.poses[a.est_index[k]].t_ns);
    EXPECT_LE(d, 2'500'000) << "nearest of 200 Hz poses is within half a period";
  }
  o.offset_s = 100.0;  // nothing overlaps any more
  try {
    associate(ref, est, o);
    FAIL() << "expected no pairs";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no pose pairs"), std::string::npos) << e.what();
  }
  Trajectory no_times = est;
  no_times.has_timestamps = false;
  EXPECT_THROW(associate(ref, no_times, AssociationOptions{}), std::invalid_argument);  // 600 vs 70 by index
  AssociationOptions bad;
  bad.max_diff_s = -1.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(EvalRpe, ZeroForIdenticalAndDriftForScaledPath) {
  // A straight 3D path (so that chord = distance travelled) with turning orientations.
  auto ref = helix();
  for (std::size_t k = 0; k < ref.poses.size(); ++k) {
    const double s = 0.5 * static_cast<double>(k);
    ref.poses[k].p_body_in_world_m = Eigen::Vector3d(0.6, 0.8, 0.05).normalized() * s;
  }
  RpeOptions o;
  o.lengths_m = {10.0, 50.0};
  const auto same = evaluateRpe(ref, ref, o);
  ASSERT_EQ(same.lengths.size(), 2u);
  EXPECT_LT(same.translation_m.max, 1e-9);
  EXPECT_LT(same.drift_pct, 1e-9);
  // Positions scaled by 1.02 about the origin (same orientations): every relative translation is
  // 2 % too long, so the drift is 2 % with SE(3) (rigid motion cannot remove it) and ~0 with Sim(3).
  Trajectory scaled = ref;
  for (auto& p : scaled.poses) p.p_body_in_world_m *= 1.02;
  const auto se3 = evaluateRpe(ref, scaled, o);
  EXPECT_NEAR(se3.drift_pct, 2.0, 0.05);  // the % uses the nominal length L (rpg): ~1 step off
  o.alignment = Alignment::kSim3;
  const auto sim3 = evaluateRpe(ref, scaled, o);
  EXPECT_NEAR(sim3.scale, 1.0 / 1.02, 1e-9);
  EXPECT_LT(sim3.drift_pct, 1e-6);
  for (const auto& l : se3.lengths) {
    EXPECT_GT(l.translation_m.n, 100u);
    EXPECT_NEAR(l.translation_pct.median, 2.0, 0.02 * 2.0) << "length " << l.length_m;
  }
  o.lengths_m = {1e6};
  EXPECT_THROW(evaluateRpe(ref, ref, o), std::invalid_argument);
}

TEST(EvalTruth, FinalErrorAsPercentOfDistanceOverRunAndWindow) {
  const auto truth = helix();
  const auto d = distanceTravelled(truth);
  // The estimate drifts east by 1.5 % of the distance travelled.
  Trajectory est = truth;
  for (std::size_t k = 0; k < est.poses.size(); ++k) est.poses[k].p_body_in_world_m.x() += 0.015 * d[k];
  TruthOptions o;
  const auto r = evaluateAgainstTruth(truth, est, o);
  EXPECT_EQ(r.stats.n, truth.poses.size());
  EXPECT_NEAR(r.final_error_pct, 1.5, 1e-9);
  EXPECT_NEAR(r.distance_travelled_m, d.back(), 1e-9);
  EXPECT_NEAR(r.start_error_m, 0.0, 1e-12);
  EXPECT_NEAR(r.stats.max, 0.015 * d.back(), 1e-9);
  // Window over the second half: distance and final error counted from the window's start.
  o.window = TimeWindow{30 * kNsPerSecond, 59 * kNsPerSecond + 900'000'000};
  const auto w = evaluateAgainstTruth(truth, est, o);
  EXPECT_EQ(w.stats.n, 300u);
  EXPECT_NEAR(w.start_error_m, 0.015 * d[300], 1e-9);
  EXPECT_NEAR(w.distance_travelled_m, d.back() - d[300], 1e-9);
  EXPECT_NEAR(w.final_error_pct, 100.0 * 0.015 * d.back() / (d.back() - d[300]), 1e-9);
  o.window = TimeWindow{100 * kNsPerSecond, 200 * kNsPerSecond};
  EXPECT_THROW(evaluateAgainstTruth(truth, est, o), std::invalid_argument);
}

TEST(EvalTrajectory, ParsesTimeWindowsAndRejectsBadOnes) {
  const auto w = parseTimeWindow("12.5:30");
  EXPECT_EQ(w.begin_ns, 12'500'000'000);
  EXPECT_EQ(w.end_ns, 30'000'000'000);
  for (const char* bad : {"12", "a:3", "5:4", "1:", ":2", "1:2x"}) EXPECT_THROW(parseTimeWindow(bad), std::invalid_argument) << bad;
}

}  // namespace
}  // namespace tamar::eval
