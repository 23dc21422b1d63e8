#include "tamar/peers/peer_odometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>


namespace tamar::peers {

std::string_view toString(PeerScale s) { return s == PeerScale::kMap ? "map" : "sog"; }

PeerScale peerScaleFromString(const std::string& s) {
  if (s == "map") return PeerScale::kMap;
  if (s == "sog") return PeerScale::kSog;
  throw std::invalid_argument("peers.scale must be 'map' or 'sog', not '" + s + "'");
}

void PeerOptions::validate() const {
  camera.validate();
  front_end.validate();
  tracker.validate();
  vo.validate();
  if (!(registration_window_s > 0.0)) throw std::invalid_argument("peers.registration_window_s must be > 0");
  if (!(registration_time_constant_s >= 0.0) || !std::isfinite(registration_time_constant_s))
    throw std::invalid_argument("peers.registration_time_constant_s must be >= 0 (0: equal weights)");
  if (registration_min_keyframes < 3) throw std::invalid_argument("peers.registration_min_keyframes must be >= 3");
  if (!(registration_min_extent_m >= 0.0)) throw std::invalid_argument("peers.registration_min_extent_m must be >= 0");
  if (!(registration_max_attitude_error_deg > 0.0 && registration_max_attitude_error_deg <= 180.0))
    throw std::invalid_argument("peers.registration_max_attitude_error_deg must be in (0, 180]");
}

namespace {
KeyframeVoOptions withFocal(KeyframeVoOptions o, double f) {
  o.setFocal(f);
  return o;
}
}  // namespace

PeerOdometry::PeerOdometry(PeerMethod method, PeerOptions options, std::shared_ptr<FrameTracks> shared_tracks)
    : method_(method), options_((options.validate(), std::move(options))), front_end_(options_.front_end),
      frame_tracks_(shared_tracks ? std::move(shared_tracks)
                                  : std::make_shared<FrameTracks>(options_.camera, options_.tracker,
                                                                  options_.water_mask_below_horizon_deg)),
      vo_(method, withFocal(options_.vo, options_.camera.fx_px)) {}

std::string PeerOdometry::name() const { return method_ == PeerMethod::kEssential5pt ? "essential5pt" : "opengv2pt"; }

void PeerOdometry::addImu(const ImuSample& s) { front_end_.addImu(s); }

void PeerOdometry::addGps(const GpsFix& fix, const Eigen::Vector3d& p) { front_end_.addGps(fix, p); }

PoseEstimate PeerOdometry::addFrame(const CameraFrame& frame) {
  const std::vector<Track>* tracks = nullptr;
  reused_ms_ = 0.0;
  if (frame.t_ns > prev_t_ns_) {
    const auto R_wc_gyro = front_end_.ready() ? front_end_.cameraOrientationAt(frame.t_ns) : std::nullopt;
    const auto tracked = frame_tracks_->track(frame, R_wc_gyro);
    tracks = tracked.tracks;
    reused_ms_ = tracked.sparedMs();
  }
  if (!tracks) return output_.lost(frame.t_ns);  // invalid, of another size, or out of order
  return addTracks(frame.t_ns, *tracks);
}

void PeerOdometry::refitRegistration(TimeNs t_ns) {
  std::vector<Eigen::Vector3d> map, world;
  std::vector<double> weights;
  const auto& records = vo_.keyframes();
  const double tau = options_.registration_time_constant_s;
  for (const auto& a : anchors_) {
    const double age_s = nsToSeconds(t_ns - a.t_ns);
    if (age_s > options_.registration_window_s) continue;
    if (records[a.record].epoch != vo_.epoch()) continue;
    map.push_back(records[a.record].pose.p_cam_in_map);
    world.push_back(a.p_in_world_m);
    // Floored at the smallest normal double: a pair far older than tau counts for nothing, but
    // never for zero (which fitMapToWorld refuses).
    if (tau > 0.0) weights.push_back(std::max(std::exp(-age_s / tau), std::numeric_limits<double>::min()));
  }
  if (static_cast<int>(map.size()) < options_.registration_min_keyframes) return;
  double extent = 0.0;
  for (const auto& w : world) extent = std::max(extent, (w - world.front()).head<2>().norm());
  if (extent < options_.registration_min_extent_m) return;
  if (const auto fit = fitMapToWorld(map, world, options_.registration_min_keyframes, 1e-6, true, weights)) {
    registration_ = fit;
    ++registrations_;
  }
}

void PeerOdometry::checkRegisteredAttitude(const Eigen::Matrix3d& R_map_cam, const Eigen::Matrix3d& R_world_cam_front_end) {
  if (!registration_) return;
  const Eigen::Matrix3d R_world_cam = registration_->R_world_map * R_map_cam;
  const double error_deg = Eigen::AngleAxisd(R_world_cam * R_world_cam_front_end.transpose()).angle() * 180.0 / M_PI;
  if (error_deg <= options_.registration_max_attitude_error_deg) return;
  vo_.discardMap();
  registration_.reset();
  anchors_.clear();
  ++maps_discarded_;
}

PoseEstimate PeerOdometry::addTracks(TimeNs t_ns, const std::vector<Track>& tracks) {
  if (t_ns <= prev_t_ns_) return output_.lost(t_ns);
  PoseEstimate out;
  out.t_ns = t_ns;
  out.status = TrackingStatus::kInitialising;
  const auto R_wc_gyro = front_end_.ready() ? front_end_.cameraOrientationAt(t_ns) : std::nullopt;
  const auto p_gps = front_end_.anchor(t_ns);
  const VoResult vo = vo_.track(t_ns, tracks, R_wc_gyro, p_gps);
  ++vo_statuses_[std::string(toString(vo.status))];
  out.quality.tracks = vo.tracks;
  out.quality.inliers = vo.inliers;
  out.quality.parallax_deg = vo.parallax_deg;
  if (p_gps) {
    if (!gps_track_m_ || !output_.previousAnchored()) {  // a new GPS segment: a new track, new pairs
      gps_track_m_ = *p_gps;
      if (options_.register_to_velocity) anchors_.clear();
    }
    else gps_track_m_ = *gps_track_m_ + front_end_.gpsVelocityWorld() * nsToSeconds(t_ns - prev_t_ns_);
  }
  if (vo.keyframe && p_gps) {
    anchors_.push_back({vo_.keyframes().size() - 1, t_ns, options_.register_to_velocity ? *gps_track_m_ : *p_gps});
    while (!anchors_.empty() && nsToSeconds(t_ns - anchors_.front().t_ns) > options_.registration_window_s)
      anchors_.erase(anchors_.begin());
    refitRegistration(t_ns);
    // The map's own rotations only: opengv2pt's are the gyro's.
    if (method_ == PeerMethod::kEssential5pt && R_wc_gyro) checkRegisteredAttitude(vo.pose.R_map_cam, *R_wc_gyro);
  }
  out = output_.choose(out, R_wc_gyro, p_gps, vo.pose.p_cam_in_map,
                       [&](const Eigen::Matrix3d& R) { return outagePose(t_ns, vo, R); });
  prev_p_map_ = vo.pose.p_cam_in_map;
  prev_t_ns_ = t_ns;
  return out;
}

PoseEstimate PeerOdometry::outagePose(TimeNs t_ns, const VoResult& vo, const Eigen::Matrix3d& R_wc_gyro) {
  PoseEstimate out;
  out.t_ns = t_ns;
  out.quality.tracks = vo.tracks;
  out.quality.inliers = vo.inliers;
  out.quality.parallax_deg = vo.parallax_deg;
  const double dt = nsToSeconds(t_ns - prev_t_ns_);
  Eigen::Vector3d p = output_.previous()->translation();
  if (!registration_) {
    // No metric map (never registered): the front end's dead-reckoned prior, and say so.
    out.status = TrackingStatus::kDegraded;
    out.T_world_cam.linear() = R_wc_gyro;
    out.T_world_cam.translation() = output_.deadReckoned(front_end_, prev_t_ns_, t_ns, R_wc_gyro);
    return out;
  }
  const Eigen::Vector3d& offset_m = output_.outageOffset(*registration_);  // continuity at the outage start
  if (options_.scale == PeerScale::kMap) {
    p = registration_->apply(vo.pose.p_cam_in_map) + offset_m;
  } else {
    // The direction from the map, the length from the last speed over ground.
    const Eigen::Vector3d step = registration_->R_world_map * (vo.pose.p_cam_in_map - prev_p_map_);
    if (step.norm() > 1e-9) last_step_dir_world_ = step.normalized();
    p += last_step_dir_world_ * front_end_.speedOverGroundMps() * dt;
  }
  out.T_world_cam.linear() = method_ == PeerMethod::kOpengv2pt
                                 ? R_wc_gyro
                                 : Eigen::Matrix3d(registration_->R_world_map * vo.pose.R_map_cam);
  out.T_world_cam.translation() = p;
  out.status = vo.status == TrackingStatus::kInitialising ? TrackingStatus::kDegraded : vo.status;
  return out;
}

PeerStats PeerOdometry::stats() const {
  PeerStats s;
  s.keyframes = vo_.keyframes().size();
  s.map_points = vo_.mapPoints();
  s.map_points_created = vo_.mapPointsCreated();
  s.far_points = vo_.farPoints();
  s.map_losses = vo_.epoch() - maps_discarded_;  // a discarded map starts a new epoch too
  s.registrations = registrations_;
  s.maps_discarded = maps_discarded_;
  s.scale = registration_ ? registration_->scale : 0.0;
  s.vo_statuses = vo_statuses_;
  return s;
}

}  // namespace tamar::peers
