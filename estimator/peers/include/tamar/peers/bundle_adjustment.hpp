// Local bundle adjustment of the keyframe peers with Ceres: the last N keyframes and the map
// points they see, reprojection residuals in pixels, a robust (Huber) loss, automatic derivatives.
// Gauge (7 DOF for a monocular map): the oldest `fixed_keyframes` are held (position, orientation,
// scale; 2 here, 4 in KeyframeVoOptions). With `fixed_keyframes: 1` only the oldest is held and
// the scale by the largest coordinate of the next one's offset from it (ceres::SubsetManifold);
// measured worse on the synthetic bank (essential5pt 13 % scale drift per 100 m against 7 %), so
// not the default.
// opengv2pt holds every rotation (they come from the gyro) and adjusts positions and points only;
// tamar's gyro-bias state (gyro_noise_rad_per_sqrt_s > 0, off by default) adjusts them too, under
// the gyro's relative rotations less one bias per window (docs/tamar.md, "The gyro-bias state").
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "tamar/peers/map_geometry.hpp"

namespace ceres {
class CostFunction;
}

namespace tamar::peers {

struct BundleAdjustmentOptions {
  /// Levenberg-Marquardt iterations (Ceres stops earlier once converged). 30, not 10: a sideways
  /// motion past a bank leaves one weak direction (a yaw growing with the distance, traded for a
  /// shift of every inverse depth), and 10 iterations stopped short along it (docs/peers.md,
  /// "The sideways ambiguity").
  int max_iterations = 30;
  double huber_px = 1.5;      ///< Huber loss scale (pixels)
  double focal_px = 660.0;    ///< residuals in pixels
  int fixed_keyframes = 2;    ///< the oldest ones in the window held (1: the next holds the scale)
  /// Beyond the peers (`tamar` only; 0 = off): the boat's dynamics as a prior, the velocity change
  /// between consecutive keyframe steps ~ N(0, (accel_sigma_mps2 * dt)^2) per axis (m/s^2).
  double accel_sigma_mps2 = 0.0;
  /// Beyond the peers (`tamar` only; 0 = off): the crab angle (the direction of travel against the
  /// camera's heading, in the level plane) as a random walk, its change between consecutive
  /// keyframe steps ~ N(0, sigma^2 dt) (rad/sqrt(s)). Scale-free, unlike the acceleration prior: it
  /// bounds only the motion towards or away from the bank, which a side-looking camera sees least.
  double crab_rate_sigma_rad_per_sqrt_s = 0.0;
  /// Beyond the peers (`tamar` only; 0 = off, the rotations are the gyro's and held): the gyro's
  /// relative rotation between consecutive keyframes becomes a prior, with this angle random walk
  /// (rad/sqrt(s)), and the rotations and a constant gyro bias are adjusted with the points.
  double gyro_noise_rad_per_sqrt_s = 0.0;
  /// The bias's prior about its last estimate (rad/s per axis), in each adjustment.
  double gyro_bias_sigma_radps = 1e-4;
  void validate() const;
};

/// The gyro bias estimated by the bundle adjustment (camera axes, rad/s): the gyro reads the true
/// rate plus this. In and out of bundleAdjust (the prior's mean in, the estimate out).
struct GyroBias {
  Eigen::Vector3d b_cam_radps = Eigen::Vector3d::Zero();
};

struct BaCamera {
  MapPose pose;
  bool fixed = false;           ///< held (gauge)
  bool fixed_rotation = false;  ///< rotation held (known from the gyro)
  int fixed_coordinate = -1;    ///< 0..2: this position coordinate held (the scale gauge)
  double t_s = 0.0;             ///< time (s), for the dynamics prior
  /// Beyond the peers (`tamar` only): a prior on the position (map = world), e.g. the GPS track.
  std::optional<Eigen::Vector3d> p_prior;
  double p_prior_sigma_m = 1.0;
  /// Beyond the peers (`tamar` only): the gyro's attitude at this camera (map axes, before any bias
  /// correction), for the relative-rotation prior.
  std::optional<Eigen::Matrix3d> R_map_cam_gyro;
};

struct BaObservation {
  int camera = 0;               ///< index into the cameras
  int point = 0;                ///< index into the points
  Eigen::Vector3d m = Eigen::Vector3d::UnitZ();  ///< normalised projection
};

/// A point hosted by one camera (anchored inverse depth, as OKVIS, DSO and Basalt keep theirs):
/// the host's observed bearing, fixed, and an inverse depth along it (1 / map units; 0 = at
/// infinity). Far points (the hills, the skyline) that no keyframe baseline can triangulate then
/// still hold the window's rotations: their flow is rotation alone. The adjustment keeps
/// inverse_depth >= 0.
struct BaHostedPoint {
  int host = 0;                                       ///< index into the cameras
  Eigen::Vector3d m_host = Eigen::Vector3d::UnitZ();  ///< normalised projection in the host
  double inverse_depth = 0.0;
};

/// An observation of a hosted point by another camera (the host's own is its bearing).
struct BaHostedObservation {
  int camera = 0;
  int point = 0;  ///< index into the hosted points
  Eigen::Vector3d m = Eigen::Vector3d::UnitZ();
};

struct BaHostedPoints {
  std::vector<BaHostedPoint> points;
  std::vector<BaHostedObservation> observations;
};

struct BaReport {
  double initial_rms_px = 0.0;  ///< RMS reprojection error before (pixels, no loss)
  double final_rms_px = 0.0;    ///< and after
  int iterations = 0;
  bool converged = false;
};

/// The reprojection residual r = f (pi(R^T (X - p)) - m) (pixels) of one observation, as a Ceres
/// autodiff cost over (angle-axis of R_map_cam [3], p_cam_in_map [3], X [3]).
std::unique_ptr<ceres::CostFunction> makeReprojectionCost(const Eigen::Vector3d& m, double focal_px);

/// The dynamics prior of three consecutive cameras a, b, c (times t_a < t_b < t_c):
/// r = ((p_c - p_b)/(t_c - t_b) - (p_b - p_a)/(t_b - t_a)) / (sigma * (t_c - t_a) / 2), 3 residuals.
std::unique_ptr<ceres::CostFunction> makeAccelerationCost(double t_a, double t_b, double t_c, double sigma_mps2);

/// The crab prior of three consecutive cameras a, b, c (times t_a < t_b < t_c), with the azimuths
/// (rad, in the map's level plane) of cameras b's and c's optical axes: u = the step b - a turned by
/// -heading_b, v = the step c - b turned by -heading_c, r = angle(u, v) / (sigma sqrt((t_c - t_a)/2)),
/// 1 residual over (p_a [3], p_b [3], p_c [3]).
std::unique_ptr<ceres::CostFunction> makeCrabRateCost(double t_a, double t_b, double t_c, double heading_b_rad,
                                                      double heading_c_rad, double sigma_rad_per_sqrt_s);

/// The gyro prior of two consecutive cameras a, b (dt = t_b - t_a > 0): with the gyro's relative
/// rotation dR = R_a_gyro^T R_b_gyro, r = Log((dR Exp(-b dt))^T R_a^T R_b) / (sigma sqrt(dt)),
/// 3 residuals over (angle-axis of R_a [3], angle-axis of R_b [3], bias [3]).
std::unique_ptr<ceres::CostFunction> makeGyroCost(const Eigen::Matrix3d& dR_gyro_a_b, double dt_s, double sigma_rad_per_sqrt_s);

/// The hosted point's residual r = f (pi(R^T (R_h u + rho (p_h - p))) - m) (pixels), u the host's
/// unit bearing: the point X = p_h + R_h u / rho seen from (R, p), multiplied through by rho so that
/// rho = 0 is the point at infinity. Autodiff over (angle-axis of R_h [3], p_h [3], angle-axis of
/// R [3], p [3], rho [1]).
std::unique_ptr<ceres::CostFunction> makeHostedReprojectionCost(const Eigen::Vector3d& m_host, const Eigen::Vector3d& m,
                                                                double focal_px);

/// Adjusts `cameras` and `points` in place. Throws std::invalid_argument on indices out of range.
/// `gyro_bias`: with options.gyro_noise_rad_per_sqrt_s > 0, the bias's prior mean in, its estimate
/// out (nullptr: the gyro prior is not used). `hosted`: far points, adjusted with the rest (their
/// inverse depths in place); the report's RMS is over `observations` alone.
BaReport bundleAdjust(std::vector<BaCamera>& cameras, std::vector<Eigen::Vector3d>& points,
                      const std::vector<BaObservation>& observations, const BundleAdjustmentOptions& options,
                      GyroBias* gyro_bias = nullptr, BaHostedPoints* hosted = nullptr);

}  // namespace tamar::peers
