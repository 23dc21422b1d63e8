#include "tamar/estimator/dead_reckoning.hpp"

namespace tamar {

DeadReckoning::DeadReckoning(DeadReckoningOptions options)
    : options_((options.validate(), std::move(options))), front_end_(options_.front_end) {}

void DeadReckoning::addGps(const GpsFix& fix, const Eigen::Vector3d& p) {
  if (front_end_.addGps(fix, p).heading_aligned) {
    // The world turned about z: the position chain restarts from the next anchor.
    have_position_ = false;
    last_anchored_ = false;
  }
}

PoseEstimate DeadReckoning::emit(TimeNs t, const Eigen::Matrix3d& R, const Eigen::Vector3d& p, TrackingStatus st) {
  PoseEstimate e;
  e.t_ns = t;
  e.T_world_cam.linear() = R;
  e.T_world_cam.translation() = p;
  e.status = st;
  last_pose_ = e;
  return e;
}

PoseEstimate DeadReckoning::addFrame(const CameraFrame& frame) {
  ++stats_.frames;
  const Eigen::Matrix3d R_last = last_pose_.T_world_cam.linear();
  const Eigen::Vector3d p_last = last_pose_.T_world_cam.translation();
  if (frame.t_ns < 0 || frame.t_ns <= last_frame_t_) {
    ++stats_.bad_frames;
    PoseEstimate e = last_pose_;
    e.t_ns = frame.t_ns;
    e.status = TrackingStatus::kLost;
    return e;
  }
  const TimeNs t_prev = last_frame_t_;
  last_frame_t_ = frame.t_ns;
  const TimeNs t = frame.t_ns;
  const auto R_opt = front_end_.cameraOrientationAt(t);
  if (!R_opt || !front_end_.ready()) {
    have_position_ = false;
    return emit(t, R_opt ? *R_opt : R_last, p_last, TrackingStatus::kInitialising);
  }
  MotionPrior prior;
  if (have_position_) {
    MotionPriorInput in;
    in.p_prev_cam_in_world = p_last;
    in.t_prev_ns = t_prev;
    in.prev_gps_anchored = last_anchored_;
    in.t_ns = t;
    in.R_world_cam = *R_opt;
    in.hold_height = options_.hold_height;
    prior = front_end_.predict(in);
  }
  if (const auto gps_p = front_end_.anchor(t)) {
    if (had_dr_frames_) {
      ++stats_.reanchors;
      stats_.last_reanchor_jump_m = (*gps_p - prior.p_pred_cam_in_world).norm();
      had_dr_frames_ = false;
    }
    have_position_ = true;
    last_anchored_ = true;
    return emit(t, *R_opt, *gps_p, TrackingStatus::kGpsAnchored);
  }
  if (!have_position_) return emit(t, *R_opt, p_last, TrackingStatus::kInitialising);
  last_anchored_ = false;
  had_dr_frames_ = true;
  return emit(t, *R_opt, prior.p_pred_cam_in_world,
              prior.v_dir_world ? TrackingStatus::kTracking : TrackingStatus::kDegraded);
}

}  // namespace tamar
