// Map geometry of the keyframe peers: absolute pose of a frame against the local map, and
// triangulation of new map points between two keyframes, each with the library the peer's method
// uses (OpenCV for essential5pt, OpenGV for opengv2pt). Frames: `map` is the peer's local map
// frame (metric up to the similarity fitted to GPS, registration.hpp); `cam` the optical frame;
// m = (x/z, y/z, 1) undistorted normalised projections.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

namespace tamar::peers {

/// A camera pose in the map: T_map_cam maps camera coordinates into the map.
struct MapPose {
  Eigen::Matrix3d R_map_cam = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_cam_in_map = Eigen::Vector3d::Zero();
};

struct AbsolutePoseOptions {
  double threshold_px = 2.0;  ///< RANSAC reprojection threshold (pixels)
  double focal_px = 660.0;    ///< to express it in normalised units
  int max_iterations = 200;
  double confidence = 0.99;
  int min_inliers = 12;
  void validate() const;
};

struct AbsolutePose {
  MapPose pose;
  int inliers = 0;
  std::vector<char> inlier;  ///< per correspondence
};

/// essential5pt: cv::solvePnPRansac (EPnP minimal sets) then cv::solvePnPRefineLM on its inliers.
/// Vision alone: the rotation is estimated too. nullopt when it fails or has too few inliers.
std::optional<AbsolutePose> pnpPose(const std::vector<Eigen::Vector3d>& p_in_map, const std::vector<Eigen::Vector3d>& m,
                                    const AbsolutePoseOptions& options);

/// opengv2pt: OpenGV's AbsolutePoseSacProblem with the TWOPT algorithm (rotation known, from the
/// gyro: R_map_cam given), then the position refit on its inliers by linear least squares with the
/// rotation held: sum_i (I - b_i b_i^T)(c - X_i) = 0, b_i = R m_i / |m_i|.
std::optional<AbsolutePose> knownRotationPose(const std::vector<Eigen::Vector3d>& p_in_map,
                                              const std::vector<Eigen::Vector3d>& m, const Eigen::Matrix3d& R_map_cam,
                                              const AbsolutePoseOptions& options);

struct TriangulationOptions {
  double min_parallax_deg = 1.0;     ///< angle between the two rays at the point
  double max_reprojection_px = 2.0;  ///< in either view
  double focal_px = 660.0;
  void validate() const;
};

enum class Triangulator { kOpenCv, kOpenGv };

/// Points seen as m_a in view a and m_b in view b, in the map; nullopt for a point that fails the
/// parallax, cheirality or reprojection checks. kOpenCv: cv::triangulatePoints (linear DLT);
/// kOpenGv: opengv::triangulation::triangulate2.
std::vector<std::optional<Eigen::Vector3d>> triangulate(Triangulator method, const MapPose& a, const MapPose& b,
                                                        const std::vector<Eigen::Vector3d>& m_a,
                                                        const std::vector<Eigen::Vector3d>& m_b,
                                                        const TriangulationOptions& options);

/// Pixel reprojection error of p_in_map in a camera at `pose` observing m; +inf behind the camera.
double reprojectionErrorPx(const MapPose& pose, const Eigen::Vector3d& p_in_map, const Eigen::Vector3d& m,
                           double focal_px);

}  // namespace tamar::peers
