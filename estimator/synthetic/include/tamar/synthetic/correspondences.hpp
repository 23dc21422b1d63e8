// Seeded synthetic correspondences for the translation solvers: points from 3 m to 5 km (log-
// uniform depth), 1-3 views after the home view, pixel noise on an 800x600 Flea3-like camera
// (with its distortion), and a fraction of outliers. Motion is that of a side-looking camera on a
// boat: mostly along the camera x axis, with a little sway, heave and wave rotation.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/estimator/translation_solver.hpp"

namespace tamar::synthetic {

struct CorrespondenceOptions {
  int points_per_view = 100;     ///< correspondences in each view after the home view
  int views_after_home = 1;      ///< 1..3
  double min_depth_m = 3.0;
  double max_depth_m = 5000.0;   ///< depth is log-uniform in [min, max] along the home ray
  double noise_px = 1.0;         ///< Gaussian pixel noise (each coordinate), both views
  double outlier_fraction = 0.0; ///< in [0, 0.5]
  double min_outlier_angle_deg = 10.0;  ///< an outlier is off its true epipolar plane by at least this
  double step_m = 1.0;           ///< camera displacement per view (m)
  double lateral_fraction = 0.1; ///< sway/heave relative to step_m (random)
  double max_rotation_rad = 0.05;///< per-view wave rotation (random axis)
  bool pure_rotation = false;    ///< no translation at all
  bool random_homes = true;      ///< view k's features have a random home in [0, k-1]; else home 0
  PinholeRadtan camera = flea3Default();
  std::uint64_t seed = 1;

  void validate() const;  ///< throws std::invalid_argument naming the field
};

struct CorrespondenceScene {
  std::vector<KnownView> views;  ///< true poses; views[0] is the home view of the first pair
  /// observations[k-1]: correspondences of view k (k >= 1); Correspondence::home indexes `views`.
  std::vector<std::vector<Correspondence>> observations;
  std::vector<std::vector<char>> is_outlier;   ///< same shape as observations
  std::vector<std::vector<double>> depth_m;    ///< depth of each point in its home view
};

CorrespondenceScene makeCorrespondences(const CorrespondenceOptions& options);

}  // namespace tamar::synthetic
