// Local bundle adjustment of the keyframe peers with Ceres: the last N keyframes and the map
// points they see, reprojection residuals in pixels, a robust (Huber) loss, the gauge fixed by
// holding the oldest keyframes (two fix position, orientation and scale), automatic derivatives.
// opengv2pt holds every rotation (they come from the gyro) and adjusts positions and points only.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "tamar/peers/map_geometry.hpp"

namespace ceres {
class CostFunction;
}

namespace tamar::peers {

struct BundleAdjustmentOptions {
  int max_iterations = 10;
  double huber_px = 1.5;      ///< Huber loss scale (pixels)
  double focal_px = 660.0;    ///< residuals in pixels
  int fixed_keyframes = 2;    ///< the oldest ones in the window: gauge (and scale) fixed
  void validate() const;
};

struct BaCamera {
  MapPose pose;
  bool fixed = false;           ///< held (gauge)
  bool fixed_rotation = false;  ///< rotation held (known from the gyro)
};

struct BaObservation {
  int camera = 0;               ///< index into the cameras
  int point = 0;                ///< index into the points
  Eigen::Vector3d m = Eigen::Vector3d::UnitZ();  ///< normalised projection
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

/// Adjusts `cameras` and `points` in place. Throws std::invalid_argument on indices out of range.
BaReport bundleAdjust(std::vector<BaCamera>& cameras, std::vector<Eigen::Vector3d>& points,
                      const std::vector<BaObservation>& observations, const BundleAdjustmentOptions& options);

}  // namespace tamar::peers
