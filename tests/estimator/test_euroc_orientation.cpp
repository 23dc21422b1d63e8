// The orientation integrator on a real gyro (EuRoC V1_02 ADIS16448, 200 Hz) against the Vicon
// attitude, with and without the gyro bias given in gt0; and the static bias estimator.
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "tamar/estimator/orientation_integrator.hpp"
#include "tamar/estimator/so3.hpp"
#include "tamar/estimator/visual_odometry.hpp"
#include "tamar/test/data.hpp"

namespace tamar {
namespace {

std::vector<std::vector<double>> readCsv(const std::filesystem::path& p) {
  std::ifstream in(p);
  EXPECT_TRUE(in) << "cannot open " << p;
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> cols;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cols.push_back(std::stod(c));
    rows.push_back(cols);
  }
  return rows;
}

struct Drift {
  double at10_deg, at40_deg;
  double end_s;  ///< the time of the "40 s" comparison
};

Drift integrate(const std::vector<std::vector<double>>& imu, const std::vector<std::vector<double>>& gt, bool use_bias) {
  auto R_gt = [&](const std::vector<double>& r) {
    return Eigen::Quaterniond(r[4], r[5], r[6], r[7]).normalized().toRotationMatrix();  // q_RS: imu in world
  };
  const auto t0 = static_cast<TimeNs>(gt.front()[0]);
  OrientationOptions oo;
  oo.history_s = 60.0;  // keep the whole run for the comparison
  OrientationIntegrator integ(oo);
  integ.setInitialOrientation(R_gt(gt.front()));
  if (use_bias) integ.setGyroBias(Eigen::Vector3d(gt.front()[11], gt.front()[12], gt.front()[13]));
  for (const auto& r : imu) {
    const auto t = static_cast<TimeNs>(r[0]);
    if (t < t0) continue;
    ImuSample s;
    s.t_ns = t;
    s.gyro_radps = {r[1], r[2], r[3]};
    s.accel_mps2 = {r[4], r[5], r[6]};
    integ.integrate(s);
  }
  auto driftAt = [&](double t_s) {
    const TimeNs want = t0 + secondsToNs(t_s);
    const auto* best = &gt.front();
    for (const auto& r : gt)
      if (std::abs(static_cast<double>(static_cast<TimeNs>(r[0]) - want)) < std::abs(static_cast<double>(static_cast<TimeNs>((*best)[0]) - want)))
        best = &r;
    const auto R = integ.orientationAt(static_cast<TimeNs>((*best)[0]));
    EXPECT_TRUE(R) << "no orientation at " << t_s << " s";
    return R ? rotationAngle(R_gt(*best).transpose() * *R) * 180.0 / M_PI : 1e9;
  };
  // The IMU file ends about 1 s after the last Vicon sample it overlaps: "40 s" is the end of both.
  const double end_s = nsToSeconds(std::min(static_cast<TimeNs>(gt.back()[0]), integ.lastTime()) - t0) - 0.01;
  return {driftAt(10.0), driftAt(std::min(40.0, end_s)), std::min(40.0, end_s)};
}

TEST(EurocOrientation, GyroIntegrationDriftAgainstVicon) {
  TAMAR_REQUIRE_DATA(dir, "euroc-v102-imu-vicon/mav0");
  const auto imu = readCsv(dir / "imu0/data.csv");
  const auto gt = readCsv(dir / "gt0/data.csv");
  ASSERT_GT(imu.size(), 7000u);
  ASSERT_GT(gt.size(), 3000u);
  const Drift with = integrate(imu, gt, true), without = integrate(imu, gt, false);
  std::printf("EuRoC V1_02 gyro vs Vicon: drift with gt0 bias %.3f deg @10 s, %.3f deg @%.1f s; "
              "without bias %.3f deg @10 s, %.3f deg @%.1f s\n",
              with.at10_deg, with.at40_deg, with.end_s, without.at10_deg, without.at40_deg, without.end_s);
  EXPECT_GT(with.end_s, 38.0);
  EXPECT_LT(with.at10_deg, 1.0);
  EXPECT_LT(with.at40_deg, 3.0);
  // Without the bias (~0.08 rad/s on z) the attitude drifts by tens of degrees: the bias matters.
  EXPECT_GT(without.at10_deg, 5.0 * with.at10_deg);
}

TEST(GyroBias, EstimatedWhileStatic) {
  VoOptions opt;
  opt.R_world_imu_initial = Eigen::Matrix3d::Identity();
  VisualOdometry vo(opt);
  std::mt19937_64 rng(31);
  std::normal_distribution<double> N(0.0, 1.0);
  const Eigen::Vector3d bias(0.004, -0.012, 0.02);
  for (int i = 0; i < 600; ++i) {  // 3 s at 200 Hz, static, white noise 0.001 rad/s
    ImuSample s;
    s.t_ns = i * 5'000'000LL;
    s.gyro_radps = bias + Eigen::Vector3d(N(rng), N(rng), N(rng)) * 1e-3;
    s.accel_mps2 = Eigen::Vector3d(0, 0, 9.80665) + Eigen::Vector3d(N(rng), N(rng), N(rng)) * 0.01;
    vo.addImu(s);
  }
  EXPECT_GE(vo.stats().bias_updates, 1u);
  EXPECT_LT((vo.gyroBias() - bias).norm(), 3e-4);
  // Turning (0.3 rad/s sinusoid): no update.
  VisualOdometry moving(opt);
  for (int i = 0; i < 600; ++i) {
    ImuSample s;
    s.t_ns = i * 5'000'000LL;
    s.gyro_radps = bias + Eigen::Vector3d(0, 0, 0.3 * std::sin(i * 0.02));
    s.accel_mps2 = Eigen::Vector3d(0, 0, 9.80665);
    moving.addImu(s);
  }
  EXPECT_EQ(moving.stats().bias_updates, 0u);
}

}  // namespace
}  // namespace tamar
