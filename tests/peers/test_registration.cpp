// The map-to-world similarity (registration.hpp): Eigen::umeyama with equal weights, and the
// weighted closed form that lets the recent keyframes of a walking map count more.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "tamar/peers/registration.hpp"

namespace tamar::peers {
namespace {

double yawDeg(const MapToWorld& f) { return std::atan2(f.R_world_map(1, 0), f.R_world_map(0, 0)) * 180.0 / M_PI; }

MapToWorld similarity(double scale, double yaw_deg, const Eigen::Vector3d& t) {
  MapToWorld s;
  s.scale = scale;
  s.R_world_map = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  s.t_world_m = t;
  return s;
}

// A wandering track in the map (seeded), and its world positions under `truth`, with noise.
void track(std::mt19937& rng, int n, const MapToWorld& truth, double noise_m, std::vector<Eigen::Vector3d>& map,
           std::vector<Eigen::Vector3d>& world) {
  std::normal_distribution<double> step(0.0, 0.3), noise(0.0, noise_m);
  Eigen::Vector3d p = map.empty() ? Eigen::Vector3d::Zero() : map.back();
  for (int i = 0; i < n; ++i) {
    p += Eigen::Vector3d(1.0 + step(rng), step(rng), 0.05 * step(rng));
    map.push_back(p);
    world.push_back(truth.apply(p) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  }
}

TEST(Registration, EqualWeightsGiveEigensUmeyama) {
  std::mt19937 rng(11);
  std::vector<Eigen::Vector3d> map, world;
  track(rng, 30, similarity(1.7, 33.0, {4.0, -2.0, 0.5}), 0.2, map, world);
  const auto plain = fitMapToWorld(map, world, 4);
  const auto equal = fitMapToWorld(map, world, 4, 1e-6, true, std::vector<double>(map.size(), 0.37));
  ASSERT_TRUE(plain && equal);
  EXPECT_NEAR(equal->scale, plain->scale, 1e-12);
  EXPECT_NEAR(yawDeg(*equal), yawDeg(*plain), 1e-10);
  EXPECT_NEAR((equal->t_world_m - plain->t_world_m).norm(), 0.0, 1e-10);
  EXPECT_NEAR(plain->scale, 1.7, 0.01);
  EXPECT_NEAR(yawDeg(*plain), 33.0, 0.5);
  // Without scale: rigid, the same yaw as the weighted rigid fit.
  const auto rigid = fitMapToWorld(map, world, 4, 1e-6, false);
  const auto rigid_w = fitMapToWorld(map, world, 4, 1e-6, false, std::vector<double>(map.size(), 2.0));
  ASSERT_TRUE(rigid && rigid_w);
  EXPECT_DOUBLE_EQ(rigid->scale, 1.0);
  EXPECT_DOUBLE_EQ(rigid_w->scale, 1.0);
  EXPECT_NEAR(yawDeg(*rigid_w), yawDeg(*rigid), 1e-10);
}

// A map whose scale and yaw walked: its old keyframes relate to the world by one similarity, its
// recent ones by another. Equal weights give a mean of the two; weights decaying with age give
// the recent one.
TEST(Registration, WeightsDecayingWithAgeFollowAWalkingMap) {
  std::mt19937 rng(12);
  std::vector<Eigen::Vector3d> map, world;
  const MapToWorld old_fit = similarity(1.3, -20.0, {0, 0, 0});
  track(rng, 40, old_fit, 0.05, map, world);
  // The recent part: continuous in the world at the join, scale 1.0 and yaw -5 deg.
  MapToWorld recent = similarity(1.0, -5.0, {0, 0, 0});
  recent.t_world_m = old_fit.apply(map.back()) - recent.apply(map.back());
  track(rng, 20, recent, 0.05, map, world);
  std::vector<double> w;
  for (std::size_t i = 0; i < map.size(); ++i) w.push_back(std::exp(-static_cast<double>(map.size() - 1 - i) / 3.0));
  const auto equal = fitMapToWorld(map, world, 4);
  const auto weighted = fitMapToWorld(map, world, 4, 1e-6, true, w);
  ASSERT_TRUE(equal && weighted);
  EXPECT_GT(std::abs(equal->scale - 1.0), 0.1);  // the mean of the two: far from the recent scale
  EXPECT_NEAR(weighted->scale, 1.0, 0.02);
  EXPECT_NEAR(yawDeg(*weighted), -5.0, 1.0);
  EXPECT_GT(std::abs(yawDeg(*equal) + 5.0), 5.0);
}

TEST(Registration, RefusesBadWeights) {
  std::mt19937 rng(13);
  std::vector<Eigen::Vector3d> map, world;
  track(rng, 10, similarity(1.0, 0.0, {0, 0, 0}), 0.1, map, world);
  EXPECT_THROW(fitMapToWorld(map, world, 4, 1e-6, true, std::vector<double>(3, 1.0)), std::invalid_argument);
  std::vector<double> w(map.size(), 1.0);
  w[2] = 0.0;
  EXPECT_THROW(fitMapToWorld(map, world, 4, 1e-6, true, w), std::invalid_argument);
  w[2] = std::nan("");
  EXPECT_THROW(fitMapToWorld(map, world, 4, 1e-6, true, w), std::invalid_argument);
}

}  // namespace
}  // namespace tamar::peers
