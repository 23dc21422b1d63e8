// Translation ATE RMSE on evo's own public test trajectories must match evo's published figures
// (../shared/data/README.md) to within 1 %. evo's conventions, reproduced here:
// - `evo_ape kitti`: poses paired by index (KITTI files carry no timestamps), positions only;
// - `evo_ape euroc`: ground-truth ns -> s, each pose of the shorter trajectory matched to the
//   nearest-in-time pose of the longer one within 0.01 s;
// - `-a` (SE(3)) / `-as` (Sim(3)): Umeyama over all associated positions, estimate onto reference;
// - APE translation part: e_k = |p_ref_k - T(p_est_k)|, RMSE = sqrt(mean e_k^2).
#include <gtest/gtest.h>

#include "tamar/eval/io.hpp"
#include "tamar/eval/metrics.hpp"
#include "tamar/test/data.hpp"

namespace tamar::eval {
namespace {

double ateRmse(const Trajectory& ref, const Trajectory& est, Alignment a) {
  AteOptions o;
  o.alignment = a;
  return evaluateAte(ref, est, o).stats.rmse;
}

void expectWithinOnePercent(double ours, double evo, const char* what) {
  EXPECT_NEAR(ours, evo, 0.01 * evo) << what << ": ours " << ours << " m, evo " << evo << " m";
}

TEST(EvalReferenceFigures, Kitti00OrbSlamMatchesEvo) {
  TAMAR_REQUIRE_DATA(gt_path, "trajectories/KITTI_00_gt.txt");
  TAMAR_REQUIRE_DATA(est_path, "trajectories/KITTI_00_ORB.txt");
  const auto gt = readKitti(gt_path);
  const auto est = readKitti(est_path);
  ASSERT_EQ(gt.poses.size(), 4541u);
  ASSERT_EQ(est.poses.size(), 4541u);
  expectWithinOnePercent(ateRmse(gt, est, Alignment::kSe3), 1.30, "KITTI 00 ORB SE(3)");
  expectWithinOnePercent(ateRmse(gt, est, Alignment::kSim3), 0.94, "KITTI 00 ORB Sim(3)");
}

TEST(EvalReferenceFigures, Kitti00SptamMatchesEvo) {
  TAMAR_REQUIRE_DATA(gt_path, "trajectories/KITTI_00_gt.txt");
  TAMAR_REQUIRE_DATA(est_path, "trajectories/KITTI_00_SPTAM.txt");
  const auto gt = readKitti(gt_path);
  const auto est = readKitti(est_path);
  expectWithinOnePercent(ateRmse(gt, est, Alignment::kSe3), 3.74, "KITTI 00 S-PTAM SE(3)");
  expectWithinOnePercent(ateRmse(gt, est, Alignment::kSim3), 3.64, "KITTI 00 S-PTAM Sim(3)");
}

TEST(EvalReferenceFigures, KittiTimesFileGivesSameResultAsIndexPairing) {
  TAMAR_REQUIRE_DATA(gt_path, "trajectories/KITTI_00_gt.txt");
  TAMAR_REQUIRE_DATA(times_path, "trajectories/KITTI_00_gt_times.txt");
  TAMAR_REQUIRE_DATA(est_path, "trajectories/KITTI_00_ORB.txt");
  auto gt = readKitti(gt_path, times_path);
  auto est = readKitti(est_path);
  ASSERT_TRUE(gt.has_timestamps);
  EXPECT_NEAR(nsToSeconds(gt.poses.back().t_ns), 470.5816, 1e-4);
  // Give the estimate the same times: pairing by time must then reproduce pairing by index.
  est.has_timestamps = true;
  for (std::size_t k = 0; k < est.poses.size(); ++k) est.poses[k].t_ns = gt.poses[k].t_ns;
  const double by_time = ateRmse(gt, est, Alignment::kSe3);
  gt.has_timestamps = false;
  EXPECT_DOUBLE_EQ(by_time, ateRmse(gt, est, Alignment::kSe3));
}

TEST(EvalReferenceFigures, EurocV102MatchesEvo) {
  TAMAR_REQUIRE_DATA(gt_path, "trajectories/V102_groundtruth.csv");
  TAMAR_REQUIRE_DATA(est_path, "trajectories/V102.txt");
  const auto gt = readEurocGroundTruth(gt_path);
  const auto est = readTum(est_path);
  AteOptions o;
  const auto a = evaluateAte(gt, est, o);
  EXPECT_GT(a.stats.n, 700u);  // nearly every one of the 807 estimate poses finds a partner
  expectWithinOnePercent(a.stats.rmse, 0.092, "EuRoC V1_02 SE(3)");
  expectWithinOnePercent(ateRmse(gt, est, Alignment::kSim3), 0.084, "EuRoC V1_02 Sim(3)");
}

}  // namespace
}  // namespace tamar::eval
