#include "tamar/peers/anchored_output.hpp"

namespace tamar::peers {

PoseEstimate AnchoredOutput::lost(TimeNs t_ns) const {
  PoseEstimate out;
  out.t_ns = t_ns;
  out.status = TrackingStatus::kLost;
  if (prev_T_world_cam_) out.T_world_cam = *prev_T_world_cam_;
  return out;
}

const Eigen::Vector3d& AnchoredOutput::outageOffset(const MapToWorld& map_to_world) {
  if (!in_outage_) {
    in_outage_ = true;
    outage_offset_m_ = last_anchor_world_m_ - map_to_world.apply(last_anchor_map_);
  }
  return outage_offset_m_;
}

Eigen::Vector3d AnchoredOutput::deadReckoned(FrontEnd& front_end, TimeNs t_prev_ns, TimeNs t_ns,
                                             const Eigen::Matrix3d& R_world_cam) const {
  MotionPriorInput in;
  in.p_prev_cam_in_world = prev_T_world_cam_ ? Eigen::Vector3d(prev_T_world_cam_->translation()) : Eigen::Vector3d::Zero();
  in.t_prev_ns = t_prev_ns;
  in.prev_gps_anchored = prev_anchored_;
  in.t_ns = t_ns;
  in.R_world_cam = R_world_cam;
  return front_end.predict(in).p_pred_cam_in_world;
}

}  // namespace tamar::peers
