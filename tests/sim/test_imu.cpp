// IMU model: gravity in the SiIMU02 frame (axis 1 reads +1 g), the sense of a known rotation,
// the mounting lever arm, and the Allan deviation recovering the configured densities.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tamar/sim/sensors.hpp"

namespace tamar::sim {
namespace {
using namespace tamar::wire;

constexpr double kG = 9.80665;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

ImuOptions noiseless() {
  ImuOptions o;
  o.gyroscope_noise_density = o.gyroscope_random_walk = 0;
  o.accelerometer_noise_density = o.accelerometer_random_walk = 0;
  o.gyroscope_turn_on_bias_radps = o.accelerometer_turn_on_bias_mps2 = 0;
  o.scale_factor_ppm = o.misalignment_rad = 0;
  return o;
}

BoatState staticLevel(TimeNs t_ns = 0) {
  BoatState s;
  s.t_ns = t_ns;
  s.f_com_world_mps2 = Eigen::Vector3d(0, 0, kG);  // specific force of a body at rest: -g_vec
  return s;
}

TEST(ImuModel, StaticLevelUnitReadsPlusOneGOnAxisOne) {
  ImuModel imu(noiseless(), 1);
  const Siimu02Message m = imu.measure(staticLevel(), 0);
  EXPECT_NEAR(m.accel_g[0], 1.0, 1e-6);
  EXPECT_NEAR(m.accel_g[1], 0.0, 1e-6);
  EXPECT_NEAR(m.accel_g[2], 0.0, 1e-6);
  const ImuSample s = toImuSample(m, 0);
  EXPECT_NEAR(s.accel_mps2.z(), kG, 1e-5);  // +g along imu z after M
}

TEST(ImuModel, PitchedBowUpGravityMovesOntoAxisTwo) {
  // Bow up by 10 deg (negative pitch about y in FLU): gravity gets a component along -x body,
  // i.e. the specific force gains +x... check the sign through the SiIMU02 axis 2 (forward).
  ImuModel imu(noiseless(), 1);
  BoatState s = staticLevel();
  const double th = -10.0 / kRadToDeg;  // rotation about +y (port): negative lifts the bow
  s.T_world_body.linear() = Eigen::AngleAxisd(th, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Siimu02Message m = imu.measure(s, 0);
  // f_body = R^T (0, 0, g): x component = -sin(th) g > 0 when the bow is up.
  EXPECT_NEAR(m.accel_g[1], -std::sin(th), 1e-6);
  EXPECT_NEAR(m.accel_g[0], std::cos(th), 1e-6);
  EXPECT_GT(m.accel_g[1], 0.0);
}

TEST(ImuModel, KnownRotationHasTheRightSenseOnEachAxis) {
  ImuModel imu(noiseless(), 1);
  BoatState s = staticLevel();
  s.omega_body_radps = Eigen::Vector3d(0, 0, 0.3);  // turning to port (counter-clockwise from above)
  Siimu02Message m = imu.measure(s, 0);
  EXPECT_NEAR(m.rate_dps[0], 0.3 * kRadToDeg, 1e-4);  // axis 1 (up)
  EXPECT_NEAR(m.rate_dps[1], 0.0, 1e-6);
  EXPECT_NEAR(m.rate_dps[2], 0.0, 1e-6);
  s.omega_body_radps = Eigen::Vector3d(0.2, 0, 0);  // rolling to starboard
  m = imu.measure(s, 1);
  EXPECT_NEAR(m.rate_dps[1], 0.2 * kRadToDeg, 1e-4);  // axis 2 (forward)
  s.omega_body_radps = Eigen::Vector3d(0, 0.1, 0);  // bow down (right-handed about port)
  m = imu.measure(s, 2);
  EXPECT_NEAR(m.rate_dps[2], -0.1 * kRadToDeg, 1e-4);  // axis 3 points starboard
  // The decoded sample is right-handed again and equals the truth.
  EXPECT_TRUE(toImuSample(m, 0).gyro_radps.isApprox(s.omega_body_radps, 1e-6));
}

TEST(ImuModel, LeverArmAddsCentripetalForce) {
  ImuOptions o = noiseless();
  o.mounting.position_in_body_m = Eigen::Vector3d(1.0, 0, 0);  // 1 m ahead of the origin (and of the com in x)
  ImuModel imu(o, 1);
  BoatState s = staticLevel();
  s.omega_body_radps = Eigen::Vector3d(0, 0, 0.5);
  Eigen::Vector3d g, a;
  imu.truthAtMounting(s, g, a);
  EXPECT_NEAR(a.x(), -0.25, 1e-12);  // -w^2 r towards the centre of rotation
}

// Overlapping Allan deviation of a rate series at cluster size m samples.
double allanDeviation(const std::vector<double>& rate, double dt, std::size_t m) {
  std::vector<double> theta(rate.size() + 1, 0.0);
  for (std::size_t i = 0; i < rate.size(); ++i) theta[i + 1] = theta[i] + rate[i] * dt;
  const double tau = static_cast<double>(m) * dt;
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k + 2 * m < theta.size(); ++k, ++n) {
    const double d = theta[k + 2 * m] - 2 * theta[k + m] + theta[k];
    sum += d * d;
  }
  return std::sqrt(sum / (2.0 * tau * tau * static_cast<double>(n)));
}

TEST(ImuModel, AllanDeviationRecoversTheWhiteNoiseDensity) {
  ImuOptions o = noiseless();
  o.gyroscope_noise_density = 1.6968e-4;
  o.accelerometer_noise_density = 2.0e-3;
  ImuModel imu(o, 77);
  const double dt = 1.0 / 250.0;
  std::vector<double> gx, az;
  for (int k = 0; k < 250 * 300; ++k) {
    const Siimu02Message m = imu.measure(staticLevel(secondsToNs(k * dt)), static_cast<std::uint16_t>(k));
    const ImuSample s = toImuSample(m, 0);
    gx.push_back(s.gyro_radps.x());
    az.push_back(s.accel_mps2.z());
  }
  // White noise: sigma(tau) = N / sqrt(tau); at tau = 1 s it is N itself.
  const double g1 = allanDeviation(gx, dt, 250);
  const double a1 = allanDeviation(az, dt, 250);
  EXPECT_NEAR(g1, o.gyroscope_noise_density, 0.06 * o.gyroscope_noise_density);
  EXPECT_NEAR(a1, o.accelerometer_noise_density, 0.06 * o.accelerometer_noise_density);
  // And the slope is -1/2: at tau = 0.1 s it is sqrt(10) larger.
  EXPECT_NEAR(allanDeviation(gx, dt, 25) / g1, std::sqrt(10.0), 0.1 * std::sqrt(10.0));
}

TEST(ImuModel, AllanDeviationRecoversTheBiasRandomWalk) {
  ImuOptions o = noiseless();
  o.gyroscope_random_walk = 1.9393e-5;
  const double dt = 1.0 / 250.0;
  // Rate random walk: sigma(tau) = K sqrt(tau / 3). Average the estimate over independent units.
  double ratio_sum = 0;
  const int units = 8;
  for (int u = 0; u < units; ++u) {
    ImuModel imu(o, 1000 + u);
    std::vector<double> gz;
    for (int k = 0; k < 250 * 200; ++k)
      gz.push_back(toImuSample(imu.measure(staticLevel(secondsToNs(k * dt)), 0), 0).gyro_radps.z());
    ratio_sum += allanDeviation(gz, dt, 250 * 10) / (o.gyroscope_random_walk * std::sqrt(10.0 / 3.0));
  }
  EXPECT_NEAR(ratio_sum / units, 1.0, 0.2);
}

TEST(ImuOptions, RejectsANegativeDensityNamingTheKey) {
  ImuOptions o;
  o.gyroscope_noise_density = -1;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("imu.gyroscope_noise_density"), std::string::npos);
  }
}

}  // namespace
}  // namespace tamar::sim

namespace tamar::sim {
namespace {
using namespace tamar::wire;

// GPS model on a boat at rest at the origin: noise level, slowly varying bias, dropouts.
TEST(GpsModel, NoiseBiasAndRandomDropoutsHaveTheConfiguredStatistics) {
  GpsOptions o;
  o.bias_random_walk_m = 0.0;
  o.dropout_rate_per_hour = 0.0;
  o.antenna.position_in_body_m.setZero();
  OutageOptions off;
  off.enabled = false;
  const LocalTangentPlane plane({50.49, -4.23, 55.0});
  GpsModel gps(o, off, plane, 5);
  double ss = 0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    BoatState s;
    s.t_ns = secondsToNs(k);
    const GpsMeasurement m = gps.measure(s);
    ASSERT_TRUE(m.fix.fix_valid);
    ss += m.p_measured_in_world_m.head<2>().squaredNorm();
    // WGS84 of the fix is the measured ENU position.
    EXPECT_LT((plane.toEnu({m.fix.latitude_deg, m.fix.longitude_deg, m.fix.altitude_m}) - m.p_measured_in_world_m).norm(),
              1e-6);
  }
  EXPECT_NEAR(std::sqrt(ss / n), 1.5, 0.06);  // horizontal RMS

  // Bias alone: a slowly varying error, strongly correlated from one second to the next.
  GpsOptions b = o;
  b.horizontal_noise_m = 0.0;
  b.bias_random_walk_m = 0.3;
  GpsModel biased(b, off, plane, 6);
  std::vector<double> ex;
  for (int k = 0; k < 3000; ++k) {
    BoatState s;
    s.t_ns = secondsToNs(k);
    ex.push_back(biased.measure(s).p_measured_in_world_m.x());
  }
  double c0 = 0, c1 = 0;
  for (std::size_t k = 1; k < ex.size(); ++k) c0 += ex[k] * ex[k], c1 += ex[k] * ex[k - 1];
  EXPECT_GT(c1 / c0, 0.95);  // exp(-1 / 60) = 0.983
  // Stationary std of the Gauss-Markov bias: rw sqrt(tau / 2) = 0.3 sqrt(30) = 1.64 m.
  EXPECT_NEAR(std::sqrt(c0 / static_cast<double>(ex.size())), 0.3 * std::sqrt(30.0), 0.6);

  // Random dropouts: 60 per hour of mean length 5 s => about 60 * 5 / 3600 = 8 % of the time.
  GpsOptions d = o;
  d.dropout_rate_per_hour = 60.0;
  d.dropout_mean_length_s = 5.0;
  GpsModel dropping(d, off, plane, 7);
  int lost = 0;
  const int epochs = 36000;
  for (int k = 0; k < epochs; ++k) {
    BoatState s;
    s.t_ns = secondsToNs(k);
    const GpsMeasurement m = dropping.measure(s);
    if (!m.fix.fix_valid) {
      ++lost;
      EXPECT_TRUE(m.in_random_dropout);
    }
  }
  EXPECT_NEAR(static_cast<double>(lost) / epochs, 300.0 / 3600.0 / (1 + 300.0 / 3600.0), 0.025);
}

}  // namespace
}  // namespace tamar::sim
