#include "tamar/ours/tamar_odometry.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tamar/ours/information_budget.hpp"

namespace tamar::ours {

void TamarOptions::validate() const {
  camera.validate();
  front_end.validate();
  tracker.validate();
  vo.validate();
  if (!(vo.position_prior_sigma_m > 0.0))
    throw std::invalid_argument("tamar.vo.position_prior_sigma_m must be > 0 (tamar's map is metric from the GPS track)");
  if (!(registration_window_s > 0.0)) throw std::invalid_argument("tamar.registration_window_s must be > 0");
  if (registration_min_keyframes < 3) throw std::invalid_argument("tamar.registration_min_keyframes must be >= 3");
  if (!(registration_min_extent_m >= 0.0)) throw std::invalid_argument("tamar.registration_min_extent_m must be >= 0");
  if (!(water_mask_below_horizon_deg >= 0.0)) throw std::invalid_argument("tamar.water_mask_below_horizon_deg must be >= 0");
}

namespace {
peers::KeyframeVoOptions withFocal(peers::KeyframeVoOptions o, double f) {
  o.setFocal(f);
  return o;
}
}  // namespace

TamarOdometry::TamarOdometry(TamarOptions options, std::shared_ptr<peers::FrameTracks> shared_tracks)
    : options_((options.validate(), std::move(options))), front_end_(options_.front_end),
      frame_tracks_(shared_tracks ? std::move(shared_tracks)
                                  : std::make_shared<peers::FrameTracks>(options_.camera, options_.tracker,
                                                                         options_.water_mask_below_horizon_deg)),
      vo_(peers::PeerMethod::kOpengv2pt, withFocal(options_.vo, options_.camera.fx_px)) {
  vo_.setPriorRevision([this](TimeNs t) { return gps_segment_open_ ? gps_track_.at(t) : std::nullopt; });
}

void TamarOdometry::addImu(const ImuSample& s) { front_end_.addImu(s); }

void TamarOdometry::addGps(const GpsFix& fix, const Eigen::Vector3d& p) {
  // The front end turns its world once, when it aligns the heading, and is ready only after that;
  // tamar gives the map no attitude before, so the gyro prior never spans that turn.
  const GpsUpdate u = front_end_.addGps(fix, p);
  if (!u.accepted) return;
  if (!u.valid) {
    gps_segment_open_ = false;
    return;
  }
  if (!gps_segment_open_) {  // a new GPS segment: a new track, new pairs
    gps_track_ = GpsTrack{};
    gps_track_.p0_m = p;
    anchors_.clear();
    gps_segment_open_ = true;
  }
  gps_track_.v_world_mps.emplace_back(fix.t_ns, front_end_.gpsVelocityWorld());
}

std::optional<Eigen::Vector3d> TamarOdometry::GpsTrack::at(TimeNs t_ns) const {
  if (v_world_mps.empty() || t_ns < v_world_mps.front().first) return std::nullopt;
  Eigen::Vector3d p = p0_m;
  for (std::size_t i = 1; i < v_world_mps.size(); ++i) {
    const auto& [ta, va] = v_world_mps[i - 1];
    const auto& [tb, vb] = v_world_mps[i];
    if (t_ns <= tb) {
      const double h = nsToSeconds(t_ns - ta), T = nsToSeconds(tb - ta);
      const Eigen::Vector3d v_t = va + (vb - va) * (T > 0.0 ? h / T : 0.0);
      return p + 0.5 * (va + v_t) * h;
    }
    p += 0.5 * (va + vb) * nsToSeconds(tb - ta);
  }
  return p + v_world_mps.back().second * nsToSeconds(t_ns - v_world_mps.back().first);
}

PoseEstimate TamarOdometry::addFrame(const CameraFrame& frame) {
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

PoseEstimate TamarOdometry::addTracks(TimeNs t_ns, const std::vector<Track>& tracks) {
  if (t_ns <= prev_t_ns_) return output_.lost(t_ns);
  PoseEstimate out;
  out.t_ns = t_ns;
  out.status = TrackingStatus::kInitialising;
  const auto R_wc_gyro = front_end_.ready() ? front_end_.cameraOrientationAt(t_ns) : std::nullopt;
  const auto p_gps = front_end_.anchor(t_ns);
  // The GPS track: the receiver's velocity integrated from the first anchor of a GPS segment
  // (relative error ~ velocity noise x time, far below the 1.5 m of a single fix).
  const auto p_track = p_gps ? gps_track_.at(t_ns) : std::nullopt;  // the keyframe prior (world)
  const peers::VoResult vo = vo_.track(t_ns, tracks, R_wc_gyro, p_gps, p_track);
  out.quality.tracks = vo.tracks;
  out.quality.inliers = vo.inliers;
  out.quality.parallax_deg = vo.parallax_deg;
  if (vo.keyframe && p_track) {
    anchors_.push_back({vo_.keyframes().size() - 1, vo_.keyframes().back().t_ns});
    refitRegistration();
  }
  out = output_.choose(out, R_wc_gyro, p_gps, vo.pose.p_cam_in_map,
                       [&](const Eigen::Matrix3d& R) { return outagePose(t_ns, vo, R); });
  prev_t_ns_ = t_ns;
  return out;
}

PoseEstimate TamarOdometry::outagePose(TimeNs t_ns, const peers::VoResult& vo, const Eigen::Matrix3d& R_wc_gyro) {
  PoseEstimate out;
  out.t_ns = t_ns;
  out.quality.tracks = vo.tracks;
  out.quality.inliers = vo.inliers;
  out.quality.parallax_deg = vo.parallax_deg;
  out.T_world_cam.linear() = R_wc_gyro;
  ++stats_.outage_frames;
  if (!vo_.everInitialised()) {
    // No map yet: the front end's dead-reckoned prior, and say so.
    out.T_world_cam.translation() = output_.deadReckoned(front_end_, prev_t_ns_, t_ns, R_wc_gyro);
    out.status = TrackingStatus::kDegraded;
    return out;
  }
  // With the gyro prior on, the map's adjusted attitude (the gyro less its estimated bias).
  const bool gyro_estimated = vo_.options().bundle_adjustment.gyro_noise_rad_per_sqrt_s > 0.0;
  out.T_world_cam.linear() = registration_.R_world_map * (gyro_estimated ? vo.pose.R_map_cam : R_wc_gyro);
  // Continuity at the outage start: the last GPS anchor, as every estimator.
  out.T_world_cam.translation() = registration_.apply(vo.pose.p_cam_in_map) + output_.outageOffset(registration_);
  out.status = vo.status == TrackingStatus::kInitialising ? TrackingStatus::kDegraded : vo.status;
  if (vo.status == TrackingStatus::kTracking) ++stats_.outage_frames_from_map;
  if (vo.keyframe) accountBudget();
  return out;
}

void TamarOdometry::refitRegistration() {
  std::vector<Eigen::Vector3d> map, world;
  const auto& records = vo_.keyframes();
  for (const auto& a : anchors_) {
    if (records[a.record].epoch != vo_.epoch()) continue;
    if (nsToSeconds(anchors_.back().t_ns - a.t_ns) > options_.registration_window_s) continue;
    const auto p = gps_track_.at(a.t_ns);  // revised as fixes come
    if (!p) continue;
    map.push_back(records[a.record].pose.p_cam_in_map);
    world.push_back(*p);
  }
  const auto fit = peers::fitMapToWorld(map, world, options_.registration_min_keyframes,
                                        options_.registration_min_extent_m, /*with_scale=*/false);
  if (!fit) return;
  registration_ = *fit;
  // The priors of later adjustments, in the map: p_map = R^T (p_world - t).
  vo_.setWorldToMap(registration_.R_world_map.transpose(), -registration_.R_world_map.transpose() * registration_.t_world_m);
  ++stats_.registrations;
}

void TamarOdometry::accountBudget() {
  const auto& w = vo_.lastWindow();
  if (w.cameras.size() < 2) return;
  const Eigen::Vector3d dir = w.cameras.back().pose.p_cam_in_map - w.cameras[w.cameras.size() - 2].pose.p_cam_in_map;
  const auto share = newestPositionShare(w.cameras, w.points, w.observations, vo_.options().bundle_adjustment, dir);
  if (!share) return;
  ++stats_.budget_keyframes;
  along_sum_ += share->along_images;
  cross_sum_ += share->cross_images;
}

TamarStats TamarOdometry::stats() const {
  TamarStats s = stats_;
  s.keyframes = vo_.keyframes().size();
  s.map_points = vo_.mapPoints();
  s.map_points_created = vo_.mapPointsCreated();
  s.map_losses = vo_.epoch();
  s.gyro_bias_cam_radps = vo_.gyroBias().b_cam_radps;
  s.yaw_correction_deg = std::atan2(registration_.R_world_map(1, 0), registration_.R_world_map(0, 0)) * 180.0 / M_PI;
  if (s.budget_keyframes > 0) {
    s.along_images_share = along_sum_ / static_cast<double>(s.budget_keyframes);
    s.cross_images_share = cross_sum_ / static_cast<double>(s.budget_keyframes);
  }
  return s;
}

}  // namespace tamar::ours
