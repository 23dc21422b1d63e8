// The output side the map estimators share (the peers and tamar): while the fix is valid, the GPS
// anchor; in the outage, the map's pose made continuous with the last anchor; when neither can be
// given, the last pose, lost. It keeps what that needs: the last output, whether it was anchored,
// and the world and map positions at the last anchor.
#pragma once

#include <Eigen/Geometry>
#include <optional>

#include "tamar/estimator/front_end.hpp"
#include "tamar/estimator/messages.hpp"
#include "tamar/peers/registration.hpp"

namespace tamar::peers {

class AnchoredOutput {
 public:
  /// A frame that cannot be used (out of order, a bad image): the last pose, lost.
  PoseEstimate lost(TimeNs t_ns) const;

  /// `out` carries this frame's time, status and quality. The anchor when the attitude and the fix
  /// are known (remembered with `p_cam_in_map`, the map's position at it); else `outage(R)` when
  /// the attitude is known and a pose came before; else the last pose, lost; else `out` as given.
  /// Remembers what it returns.
  template <class Outage>
  PoseEstimate choose(PoseEstimate out, const std::optional<Eigen::Matrix3d>& R_world_cam,
                      const std::optional<Eigen::Vector3d>& p_gps, const Eigen::Vector3d& p_cam_in_map, Outage&& outage) {
    if (R_world_cam && p_gps) {
      out.T_world_cam.linear() = *R_world_cam;
      out.T_world_cam.translation() = *p_gps;
      out.status = TrackingStatus::kGpsAnchored;
      in_outage_ = false;
      last_anchor_world_m_ = *p_gps;
      last_anchor_map_ = p_cam_in_map;
    } else if (R_world_cam && prev_T_world_cam_) {
      out = outage(*R_world_cam);
    } else if (prev_T_world_cam_) {
      out.T_world_cam = *prev_T_world_cam_;
      out.status = TrackingStatus::kLost;
    }
    if (out.status != TrackingStatus::kInitialising) prev_T_world_cam_ = out.T_world_cam;
    prev_anchored_ = out.status == TrackingStatus::kGpsAnchored;
    return out;
  }

  /// world = map_to_world(map) + this offset in the outage. It is fixed at the outage's first frame
  /// from the last anchor, so that the output continues from it, as every estimator's does.
  const Eigen::Vector3d& outageOffset(const MapToWorld& map_to_world);

  /// No map yet: the front end's dead-reckoned position from the last output (`t_prev_ns`).
  Eigen::Vector3d deadReckoned(FrontEnd& front_end, TimeNs t_prev_ns, TimeNs t_ns,
                               const Eigen::Matrix3d& R_world_cam) const;

  const std::optional<Eigen::Isometry3d>& previous() const { return prev_T_world_cam_; }
  bool previousAnchored() const { return prev_anchored_; }

 private:
  std::optional<Eigen::Isometry3d> prev_T_world_cam_;
  bool prev_anchored_ = false;
  bool in_outage_ = false;
  Eigen::Vector3d outage_offset_m_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_anchor_world_m_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_anchor_map_ = Eigen::Vector3d::Zero();
};

}  // namespace tamar::peers
