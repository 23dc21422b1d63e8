// Scale and registration of a peer's local map to the world (ENU) while GPS is valid: a
// similarity fitted by Umeyama (Eigen::umeyama, or its weighted form) to the keyframes' map positions and their GPS
// anchors. The map is built upright (its first keyframe takes the front end's attitude), so the
// fit is the gravity-aware one VIO systems use: scale, yaw and translation in the horizontal
// plane (2-D Umeyama: well posed on a straight track, where a 3-D fit's roll about the track is
// not), vertical offset from the means. During the outage the map carries the scale.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

namespace tamar::peers {

struct MapToWorld {
  double scale = 1.0;                                           ///< world metres per map unit
  Eigen::Matrix3d R_world_map = Eigen::Matrix3d::Identity();    ///< a yaw
  Eigen::Vector3d t_world_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d apply(const Eigen::Vector3d& p_in_map) const { return scale * (R_world_map * p_in_map) + t_world_m; }
};

/// Fits world ~ s R map + t over the pairs; nullopt with fewer than `min_pairs` pairs or when the
/// map positions span less than `min_extent` (map units) horizontally. `with_scale` false: a rigid
/// fit (scale 1), for a map that is metric already (tamar's). `weights` (one per pair, > 0; empty:
/// all equal, Eigen::umeyama itself): the weighted least-squares similarity (Umeyama's closed form
/// with weighted means and covariance), so that recent keyframes can count more.
std::optional<MapToWorld> fitMapToWorld(const std::vector<Eigen::Vector3d>& p_in_map,
                                        const std::vector<Eigen::Vector3d>& p_in_world, int min_pairs = 4,
                                        double min_extent = 1e-6, bool with_scale = true,
                                        const std::vector<double>& weights = {});

}  // namespace tamar::peers
