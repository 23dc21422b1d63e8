// Pinhole camera with radial-tangential (OpenCV "plumb bob", k1 k2 p1 p2) distortion.
// Shared by the estimator (unprojection), the simulator's camera model and the renderer
// (distortion of rendered images), so all three agree to the bit on what a pixel means.
// Frames: `cam` is the OpenCV optical frame (docs/conventions.md).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

namespace tamar {

struct PinholeRadtan {
  int width_px = 800;   ///< image width (pixels)
  int height_px = 600;  ///< image height (pixels)
  double fx_px = 1000.0, fy_px = 1000.0;  ///< focal lengths (pixels)
  double cx_px = 399.5, cy_px = 299.5;    ///< principal point (pixels, pixel-centre convention)
  double k1 = 0.0, k2 = 0.0;              ///< radial distortion
  double p1 = 0.0, p2 = 0.0;              ///< tangential distortion

  /// Throws std::invalid_argument naming the field when a value is unusable.
  void validate() const;

  /// Applies distortion to a normalised point (x/z, y/z).
  Eigen::Vector2d distort(const Eigen::Vector2d& m_undistorted) const;
  /// Inverts distort() iteratively (Gauss-Newton, converges to < 1e-12 in the image).
  Eigen::Vector2d undistort(const Eigen::Vector2d& m_distorted) const;

  /// Pixel of a point in the camera frame, with distortion; nullopt when behind the camera (z <= 0).
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_in_cam) const;
  /// Normalised Euclidean projection m = (x/z, y/z, 1) of the ray through a (distorted) pixel.
  Eigen::Vector3d unproject(const Eigen::Vector2d& pixel) const;

  bool inImage(const Eigen::Vector2d& pixel, double border_px = 0.0) const;
  bool operator==(const PinholeRadtan&) const = default;
};

/// The paper's Flea3 at 800x600: a plausible calibration (focal about 62 deg horizontal FOV).
PinholeRadtan flea3Default();

}  // namespace tamar
