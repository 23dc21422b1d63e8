// Triangulated points from the estimated poses: a viewing-only map (the paper's method never
// uses it for pose), written as ASCII PLY.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <vector>

namespace tamar {

/// Midpoint of the closest points of two rays (origins in world, directions in world).
/// nullopt when the rays are near-parallel or the point lies behind either camera.
std::optional<Eigen::Vector3d> triangulateMidpoint(const Eigen::Vector3d& origin_a, const Eigen::Vector3d& dir_a,
                                                   const Eigen::Vector3d& origin_b, const Eigen::Vector3d& dir_b,
                                                   double min_parallax_rad = 1e-3);

/// Writes `points` (world, m) as ASCII PLY. Throws std::runtime_error naming the path on failure.
void writePly(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& points);

}  // namespace tamar
