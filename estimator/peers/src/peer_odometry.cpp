#include "tamar/peers/peer_odometry.hpp"

#include "tamar/estimator/water_mask.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace tamar::peers {
namespace {
constexpr double kDeg = M_PI / 180.0;
}

void PeerOptions::validate() const {
  camera.validate();
  orientation.validate();
  tracker.validate();
  essential.validate();
  translation.validate();
  if (!(std::abs(R_body_imu.determinant() - 1.0) < 1e-6)) throw std::invalid_argument("peer.R_body_imu must be a rotation");
  if (!(min_heading_speed_mps >= 0.0)) throw std::invalid_argument("peer.min_heading_speed_mps must be >= 0");
  if (!(gps_timeout_s > 0.0)) throw std::invalid_argument("peer.gps_timeout_s must be > 0");
}

PeerOdometry::PeerOdometry(PeerMethod method, PeerOptions options)
    : method_(method), options_(std::move(options)), integrator_(options_.orientation),
      tracker_(options_.camera, options_.tracker) {
  options_.validate();
}

std::string PeerOdometry::name() const {
  return method_ == PeerMethod::kEssential5pt ? "essential5pt" : "opengv2pt";
}

void PeerOdometry::addImu(const ImuSample& s) {
  if (!s.valid() || s.frame != ImuFrame::kImuBody) return;  // the integrator would refuse it too
  if (!attitude_set_) {
    // Roll and pitch from gravity: a static accelerometer reads +g along world up.
    const Eigen::Vector3d up_in_imu =
        s.accel_mps2.norm() > 1.0 ? s.accel_mps2.normalized() : Eigen::Vector3d::UnitZ();
    integrator_.setInitialOrientation(Eigen::Quaterniond::FromTwoVectors(up_in_imu, Eigen::Vector3d::UnitZ()).toRotationMatrix());
    attitude_set_ = true;
  }
  if (!integrator_.empty() && s.t_ns <= integrator_.lastTime()) return;
  integrator_.integrate(s);
}

void PeerOdometry::addGps(const GpsFix& fix, const Eigen::Vector3d& p) {
  gps_valid_ = fix.fix_valid && fix.valid() && p.allFinite();
  if (!gps_valid_) return;
  if (!fixes_.empty() && fix.t_ns <= fixes_.back().t_ns) return;
  fixes_.push_back({fix.t_ns, p});
  while (fixes_.size() > 4) fixes_.pop_front();
  last_sog_mps_ = fix.speed_over_ground_mps;
  gps_velocity_world_ = gpsVelocityWorld(fix, options_.min_heading_speed_mps);
  if (!heading_aligned_ && attitude_set_ && !integrator_.empty() &&
      fix.speed_over_ground_mps >= options_.min_heading_speed_mps) {
    // Yaw from the course over ground, the body x axis along the course.
    const auto R_wi = integrator_.orientationAt(integrator_.lastTime());
    if (R_wi) {
      const Eigen::Vector3d fwd = (*R_wi * options_.R_body_imu.transpose()).col(0);
      const double heading = std::atan2(fwd.y(), fwd.x());
      const double wanted = (90.0 - fix.course_over_ground_deg) * kDeg;
      integrator_.rotateWorld(Eigen::AngleAxisd(wanted - heading, Eigen::Vector3d::UnitZ()).toRotationMatrix());
      heading_aligned_ = true;
    }
  }
}

std::optional<Eigen::Vector3d> PeerOdometry::gpsPositionAt(TimeNs t) const {
  // The same anchor as ours (VisualOdometry's defaults: the last 4 fixes within 4.5 s).
  if (!gps_valid_) return std::nullopt;
  return gpsAnchorPosition(fixes_, gps_velocity_world_, t, options_.gps_timeout_s, 4.5);
}

PoseEstimate PeerOdometry::addFrame(const CameraFrame& frame) {
  PoseEstimate out;
  out.t_ns = frame.t_ns;
  out.status = TrackingStatus::kInitialising;
  if (!frame.valid() || frame.image.cols != options_.camera.width_px || frame.image.rows != options_.camera.height_px ||
      frame.t_ns <= prev_t_ns_) {
    out.status = TrackingStatus::kLost;
    if (prev_T_world_cam_) out.T_world_cam = *prev_T_world_cam_;
    return out;
  }
  cv::Mat grey = frame.image;
  if (grey.channels() == 3) cv::cvtColor(frame.image, grey, cv::COLOR_BGR2GRAY);

  const auto R_wc_gyro = heading_aligned_ ? integrator_.cameraOrientationAt(frame.t_ns) : std::nullopt;
  std::optional<Eigen::Matrix3d> R_cur_prev;
  if (R_wc_gyro && prev_R_world_cam_gyro_) R_cur_prev = R_wc_gyro->transpose() * *prev_R_world_cam_gyro_;
  // The same water mask as ours (VoOptions::water_mask_below_horizon_deg): same tracks, fair.
  cv::Mat mask;
  if (R_wc_gyro && options_.water_mask_below_horizon_deg > 0.0)
    mask = belowHorizonMask(options_.camera, *R_wc_gyro, options_.water_mask_below_horizon_deg);
  const auto& tracks = tracker_.track(grey, R_cur_prev, mask);

  std::vector<Eigen::Vector3d> m_prev, m_cur;
  std::unordered_map<std::uint64_t, Eigen::Vector3d> now_m;
  for (const Track& tr : tracks) {
    now_m[tr.id] = tr.m_cur;
    if (const auto it = prev_m_.find(tr.id); it != prev_m_.end()) {
      m_prev.push_back(it->second);
      m_cur.push_back(tr.m_cur);
    }
  }
  prev_m_ = std::move(now_m);
  out.quality.tracks = static_cast<int>(m_prev.size());

  const double dt = prev_t_ns_ >= 0 ? nsToSeconds(frame.t_ns - prev_t_ns_) : 0.0;
  const auto p_gps = gpsPositionAt(frame.t_ns);
  if (R_wc_gyro && p_gps) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = *R_wc_gyro;
    T.translation() = *p_gps;
    if (prev_T_world_cam_ && dt > 0.0) last_velocity_mps_ = (T.translation() - prev_T_world_cam_->translation()) / dt;
    out.T_world_cam = T;
    out.status = TrackingStatus::kGpsAnchored;
  } else if (R_wc_gyro && prev_T_world_cam_ && prev_R_world_cam_gyro_ && dt > 0.0) {
    std::optional<RelativeMotion> rel;
    if (method_ == PeerMethod::kEssential5pt) {
      rel = essentialRelativeMotion(m_prev, m_cur, options_.essential);
    } else {
      rel = translationOnlyRelativeMotion(m_prev, m_cur, prev_R_world_cam_gyro_->transpose() * *R_wc_gyro,
                                          options_.translation);
    }
    Eigen::Isometry3d T = *prev_T_world_cam_;
    if (rel) {
      const Eigen::Matrix3d R_world_prev = prev_T_world_cam_->linear();
      // essential5pt: rotation from vision, composed; opengv2pt: the gyro's.
      T.linear() = method_ == PeerMethod::kEssential5pt ? Eigen::Matrix3d(R_world_prev * rel->R_prev_cur) : *R_wc_gyro;
      const Eigen::Vector3d step = R_world_prev * rel->p_cur_in_prev_dir * (last_sog_mps_ * dt);
      T.translation() += step;
      last_velocity_mps_ = step / dt;
      out.status = TrackingStatus::kTracking;
      out.quality.inliers = std::min(rel->inliers, out.quality.tracks);
    } else {
      // No solution: constant velocity, and say so.
      ++failed_solves_;
      T.linear() = *R_wc_gyro;
      T.translation() += last_velocity_mps_ * dt;
      out.status = TrackingStatus::kDegraded;
    }
    // Keep the rotation orthonormal after composition.
    T.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
    out.T_world_cam = T;
  } else if (prev_T_world_cam_) {
    out.T_world_cam = *prev_T_world_cam_;
    out.status = TrackingStatus::kLost;
  }

  if (out.status != TrackingStatus::kInitialising) prev_T_world_cam_ = out.T_world_cam;
  if (R_wc_gyro) prev_R_world_cam_gyro_ = R_wc_gyro;
  prev_t_ns_ = frame.t_ns;
  return out;
}

}  // namespace tamar::peers
