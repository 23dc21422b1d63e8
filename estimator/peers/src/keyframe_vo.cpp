#include "tamar/peers/keyframe_vo.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace tamar::peers {
namespace {
constexpr double kRadToDeg = 180.0 / M_PI;

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

Eigen::Matrix3d orthonormal(const Eigen::Matrix3d& R) { return Eigen::Quaterniond(R).normalized().toRotationMatrix(); }
}  // namespace

void KeyframeVoOptions::validate() const {
  auto bad = [](const char* f, const char* why) { throw std::invalid_argument(std::string(f) + " " + why); };
  if (!(keyframe_parallax_deg > 0.0)) bad("keyframe_parallax_deg", "must be > 0");
  if (keyframe_max_frames < 2) bad("keyframe_max_frames", "must be >= 2");
  if (keyframe_min_map_inliers < 0) bad("keyframe_min_map_inliers", "must be >= 0");
  if (!(keyframe_weak_parallax_deg >= 0.0 && keyframe_weak_parallax_deg <= 90.0))
    bad("keyframe_weak_parallax_deg", "must be in [0, 90]");
  if (window_keyframes < 3) bad("window_keyframes", "must be >= 3");
  if (covisible_keyframes < 0) bad("covisible_keyframes", "must be >= 0 (0: off)");
  if (init_max_frames < keyframe_max_frames) bad("init_max_frames", "must be >= keyframe_max_frames");
  if (min_init_points < 8) bad("min_init_points", "must be >= 8");
  if (lost_after_frames < 1) bad("lost_after_frames", "must be >= 1");
  if (!(max_reprojection_px > 0.0)) bad("max_reprojection_px", "must be > 0");
  essential.validate();
  translation.validate();
  absolute.validate();
  triangulation.validate();
  bundle_adjustment.validate();
  if (!(position_prior_sigma_m >= 0.0) || !std::isfinite(position_prior_sigma_m))
    bad("position_prior_sigma_m", "must be >= 0 (0: off)");
  if (bundle_adjustment.fixed_keyframes >= window_keyframes - 1)
    bad("bundle_adjustment.fixed_keyframes", "must be < window_keyframes - 1");
}

void KeyframeVoOptions::setFocal(double f) {
  essential.focal_px = translation.focal_px = absolute.focal_px = triangulation.focal_px = bundle_adjustment.focal_px = f;
}

KeyframeVo::KeyframeVo(PeerMethod method, KeyframeVoOptions options) : method_(method), options_(std::move(options)) {
  options_.validate();
}

VoResult KeyframeVo::track(TimeNs t_ns, const std::vector<Track>& tracks,
                           const std::optional<Eigen::Matrix3d>& R_gyro, const std::optional<Eigen::Vector3d>& p_hint,
                           const std::optional<Eigen::Vector3d>& p_prior) {
  Frame f;
  f.t_ns = t_ns;
  f.R_gyro_raw = R_gyro;
  f.R_gyro = correctedAttitude(t_ns, R_gyro);
  f.p_hint = p_hint;
  if (options_.position_prior_sigma_m > 0.0) f.p_prior = p_prior;
  for (const Track& tr : tracks) f.obs.emplace(tr.id, tr.m_cur);
  VoResult r;
  if (t_ns <= last_t_ns_) {  // out of order: refuse, keep the state
    r.status = TrackingStatus::kLost;
    if (last_pose_) r.pose = *last_pose_;
    return r;
  }
  if (method_ == PeerMethod::kOpengv2pt && !R_gyro) {
    r.status = ever_initialised_ ? TrackingStatus::kLost : TrackingStatus::kInitialising;
    if (last_pose_) r.pose = *last_pose_;
    return r;
  }
  if (window_.empty() && !last_pose_ && !R_gyro) {
    // No map is started before the front end has an attitude: the map must be upright (the
    // registration fits scale, yaw and a horizontal offset, taking the map's x-y plane as level).
    // A map started in the first camera's frame (y down, z along the optical axis) had its level
    // plane in x-z: the registration then dropped the motion toward the bank, so essential5pt's
    // track kept its first heading through every turn (docs/peers.md, "The map is upright").
    r.status = TrackingStatus::kInitialising;
    return r;
  }
  if (window_.empty()) {
    MapPose start;
    if (last_pose_) start = predict(t_ns, f.R_gyro);
    else start.R_map_cam = *f.R_gyro;  // the map is upright: the front end's attitude (given, above)
    if (!last_pose_ && f.p_prior) start.p_cam_in_map = R_map_world_ * *f.p_prior + t_map_world_;  // tamar: metric
    startMap(f, start);
    r.status = ever_initialised_ ? TrackingStatus::kDegraded : TrackingStatus::kInitialising;
    r.pose = start;
    setLast(t_ns, start);
    return r;
  }
  r = initialised_ ? trackMap(f) : bootstrap(f);
  setLast(t_ns, r.pose);
  return r;
}

std::optional<Eigen::Matrix3d> KeyframeVo::correctedAttitude(TimeNs t_ns, const std::optional<Eigen::Matrix3d>& R_raw) const {
  // tamar: the newest keyframe's adjusted attitude, carried on by the gyro less the estimated bias.
  if (!gyroEstimated() || !R_raw || window_.empty() || !window_.back().R_gyro_raw) return R_raw;
  const Keyframe& kf = window_.back();
  const Eigen::Vector3d minus_b_dt = -gyro_bias_.b_cam_radps * nsToSeconds(t_ns - kf.t_ns);
  const double a = minus_b_dt.norm();
  const Eigen::Matrix3d R_bias = a < 1e-15 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(a, minus_b_dt / a).toRotationMatrix();
  return orthonormal(kf.pose.R_map_cam * kf.R_gyro_raw->transpose() * *R_raw * R_bias);
}

void KeyframeVo::setLast(TimeNs t_ns, const MapPose& pose) {
  last_pose_ = pose;
  last_t_ns_ = t_ns;
}

MapPose KeyframeVo::predict(TimeNs t_ns, const std::optional<Eigen::Matrix3d>& R_gyro) const {
  MapPose p = last_pose_.value_or(MapPose{});
  if (have_velocity_ && last_t_ns_ >= 0) p.p_cam_in_map += velocity_map_ * nsToSeconds(t_ns - last_t_ns_);
  // opengv2pt's rotations are the gyro's; essential5pt holds its last visual rotation.
  if (method_ == PeerMethod::kOpengv2pt && R_gyro) p.R_map_cam = *R_gyro;
  return p;
}

void KeyframeVo::clearMap() {
  window_.clear();
  retired_.clear();
  points_.clear();
  far_.clear();
  far_rejected_.clear();
  initialised_ = false;
  frames_since_keyframe_ = 0;
  failures_ = 0;
}

void KeyframeVo::discardMap() {
  ++epoch_;
  clearMap();
  last_pose_.reset();
  have_velocity_ = false;
  keyframe_speeds_.clear();
}

void KeyframeVo::startMap(const Frame& f, const MapPose& pose) {
  clearMap();
  Keyframe kf;
  kf.t_ns = f.t_ns;
  kf.pose = pose;
  kf.R_gyro = f.R_gyro;
  kf.R_gyro_raw = f.R_gyro_raw;
  kf.p_hint = f.p_hint;
  kf.p_prior = f.p_prior;
  kf.obs = f.obs;
  kf.record = records_.size();
  records_.push_back({f.t_ns, pose, epoch_});
  window_.push_back(std::move(kf));
}

double KeyframeVo::parallaxDeg(const Keyframe& kf, const Frame& f, const Eigen::Matrix3d& R_map_cur) const {
  // De-rotated: the keyframe's ray turned into the current camera by the gyro (or, without it,
  // by the map rotations), against the current ray. Distant points give ~0.
  const Eigen::Matrix3d R_cur_kf = kf.R_gyro && f.R_gyro ? Eigen::Matrix3d(f.R_gyro->transpose() * *kf.R_gyro)
                                                         : Eigen::Matrix3d(R_map_cur.transpose() * kf.pose.R_map_cam);
  std::vector<double> a;
  a.reserve(f.obs.size());
  for (const auto& [id, m] : f.obs) {
    const auto it = kf.obs.find(id);
    if (it == kf.obs.end()) continue;
    const double c = (R_cur_kf * it->second.normalized()).dot(m.normalized());
    a.push_back(std::acos(std::clamp(c, -1.0, 1.0)) * kRadToDeg);
  }
  return median(std::move(a));
}

std::optional<RelativeMotion> KeyframeVo::twoView(const Keyframe& a, const Frame& f,
                                                  const std::vector<std::uint64_t>& ids) const {
  std::vector<Eigen::Vector3d> ma, mb;
  ma.reserve(ids.size());
  mb.reserve(ids.size());
  for (const auto id : ids) {
    ma.push_back(a.obs.at(id));
    mb.push_back(f.obs.at(id));
  }
  if (method_ == PeerMethod::kEssential5pt) return essentialRelativeMotion(ma, mb, options_.essential);
  return translationOnlyRelativeMotion(ma, mb, a.R_gyro->transpose() * *f.R_gyro, options_.translation);
}

VoResult KeyframeVo::bootstrap(const Frame& f) {
  VoResult r;
  r.status = ever_initialised_ ? TrackingStatus::kDegraded : TrackingStatus::kInitialising;
  r.pose = predict(f.t_ns, f.R_gyro);
  Keyframe& kf0 = window_.front();
  ++frames_since_keyframe_;
  std::vector<std::uint64_t> common;
  for (const auto& [id, m] : f.obs)
    if (kf0.obs.count(id)) common.push_back(id);
  std::sort(common.begin(), common.end());  // deterministic order for the RANSACs
  r.parallax_deg = parallaxDeg(kf0, f, r.pose.R_map_cam);
  const bool restart = frames_since_keyframe_ >= options_.init_max_frames ||
                       static_cast<int>(common.size()) < options_.min_init_points;
  if (r.parallax_deg < options_.keyframe_parallax_deg && frames_since_keyframe_ < options_.keyframe_max_frames && !restart)
    return r;
  const auto rel = restart && static_cast<int>(common.size()) < options_.min_init_points ? std::nullopt : twoView(kf0, f, common);
  auto giveUp = [&] {
    if (restart) startMap(f, r.pose);
    return r;
  };
  if (!rel) return giveUp();
  // The map unit: the GPS anchors' distance at the very first bootstrap; after a lost map, the
  // old map's own speed (the scale is carried); 1 with neither.
  const double dt = nsToSeconds(f.t_ns - kf0.t_ns);
  double baseline = 1.0;
  // The old map's speed: the median of its last keyframe steps, not the last step alone (the
  // steps just before a loss are often the degraded ones: bohetherick seeds 7000 and 7008 took
  // 6-9x the speed from it).
  if (have_velocity_) baseline = median(std::vector<double>(keyframe_speeds_.begin(), keyframe_speeds_.end())) * dt;
  else if (kf0.p_prior && f.p_prior && (*f.p_prior - *kf0.p_prior).norm() > 1e-3) baseline = (*f.p_prior - *kf0.p_prior).norm();
  else if (kf0.p_hint && f.p_hint && (*f.p_hint - *kf0.p_hint).norm() > 1e-3) baseline = (*f.p_hint - *kf0.p_hint).norm();
  if (!(baseline > 1e-9)) baseline = 1.0;
  MapPose cur;
  cur.R_map_cam = method_ == PeerMethod::kOpengv2pt ? *f.R_gyro : orthonormal(kf0.pose.R_map_cam * rel->R_prev_cur);
  cur.p_cam_in_map = kf0.pose.p_cam_in_map + kf0.pose.R_map_cam * rel->p_cur_in_prev_dir * baseline;
  std::vector<Eigen::Vector3d> ma, mb;
  std::vector<std::uint64_t> ids;
  for (std::size_t i = 0; i < common.size(); ++i)
    if (rel->inlier[i]) {
      ids.push_back(common[i]);
      ma.push_back(kf0.obs.at(common[i]));
      mb.push_back(f.obs.at(common[i]));
    }
  const auto X = triangulate(method_ == PeerMethod::kEssential5pt ? Triangulator::kOpenCv : Triangulator::kOpenGv,
                             kf0.pose, cur, ma, mb, options_.triangulation);
  const auto good = std::count_if(X.begin(), X.end(), [](const auto& x) { return x.has_value(); });
  if (good < options_.min_init_points) return giveUp();
  for (std::size_t i = 0; i < X.size(); ++i)
    if (X[i]) points_[ids[i]] = *X[i];
  points_created_ += static_cast<std::size_t>(good);
  pushKeyframe(f, cur);
  adjustWindow();
  cull(f);
  initialised_ = ever_initialised_ = true;
  velocity_map_ = (window_.back().pose.p_cam_in_map - window_.front().pose.p_cam_in_map) / dt;
  have_velocity_ = true;
  rememberSpeed();
  r.status = TrackingStatus::kTracking;
  r.pose = window_.back().pose;
  r.keyframe = true;
  r.inliers = static_cast<int>(good);
  r.tracks = static_cast<int>(common.size());
  return r;
}

VoResult KeyframeVo::trackMap(const Frame& f) {
  VoResult r;
  ++frames_since_keyframe_;
  std::vector<std::uint64_t> ids;
  for (const auto& [id, m] : f.obs)
    if (points_.count(id)) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  std::vector<Eigen::Vector3d> X, m;
  X.reserve(ids.size());
  m.reserve(ids.size());
  for (const auto id : ids) {
    X.push_back(points_.at(id));
    m.push_back(f.obs.at(id));
  }
  r.tracks = static_cast<int>(ids.size());
  const auto pose = method_ == PeerMethod::kEssential5pt ? pnpPose(X, m, options_.absolute)
                                                         : knownRotationPose(X, m, *f.R_gyro, options_.absolute);
  if (!pose) {
    r.pose = predict(f.t_ns, f.R_gyro);
    r.status = TrackingStatus::kDegraded;
    if (++failures_ >= options_.lost_after_frames) {
      // The map is lost: start a new one from the predicted pose (same frame, scale carried).
      r.status = TrackingStatus::kLost;
      ++epoch_;
      startMap(f, r.pose);
    }
    return r;
  }
  failures_ = 0;
  r.pose = pose->pose;
  r.inliers = pose->inliers;
  r.status = TrackingStatus::kTracking;
  r.parallax_deg = parallaxDeg(window_.back(), f, r.pose.R_map_cam);
  // A thin map: a keyframe to triangulate more, once a full window would gain a baseline by it.
  const bool window_full = static_cast<int>(window_.size()) >= options_.window_keyframes;
  const bool thin = r.inliers < options_.keyframe_min_map_inliers && frames_since_keyframe_ >= 2 &&
                    (!window_full || r.parallax_deg >= options_.keyframe_weak_parallax_deg);
  const bool need = frames_since_keyframe_ >= options_.keyframe_max_frames ||
                    r.parallax_deg >= options_.keyframe_parallax_deg || thin;
  if (need) {
    addKeyframe(f, r.pose);
    r.pose = window_.back().pose;
    r.keyframe = true;
  }
  return r;
}

std::size_t KeyframeVo::pushKeyframe(const Frame& f, const MapPose& pose) {
  Keyframe kf;
  kf.t_ns = f.t_ns;
  kf.pose = pose;
  kf.R_gyro = f.R_gyro;
  kf.R_gyro_raw = f.R_gyro_raw;
  kf.p_hint = f.p_hint;
  kf.p_prior = f.p_prior;
  kf.obs = f.obs;
  kf.record = records_.size();
  records_.push_back({f.t_ns, pose, epoch_});
  window_.push_back(std::move(kf));
  while (static_cast<int>(window_.size()) > options_.window_keyframes) {
    if (options_.covisible_keyframes > 0) retired_.push_back(std::move(window_.front()));
    window_.pop_front();
  }
  while (static_cast<int>(retired_.size()) > options_.covisible_keyframes) retired_.pop_front();
  frames_since_keyframe_ = 0;
  return window_.size() - 1;
}

void KeyframeVo::addKeyframe(const Frame& f, const MapPose& pose) {
  // The two-view method against the last keyframe: tracks it rejects are neither triangulated
  // nor kept as map points.
  const Keyframe& last = window_.back();
  std::vector<std::uint64_t> common;
  for (const auto& [id, m] : f.obs)
    if (last.obs.count(id)) common.push_back(id);
  std::sort(common.begin(), common.end());
  std::vector<std::uint64_t> rejected;
  if (const auto rel = twoView(last, f, common))
    for (std::size_t i = 0; i < common.size(); ++i)
      if (!rel->inlier[i]) rejected.push_back(common[i]);
  const TimeNs t_prev = last.t_ns;
  const Eigen::Vector3d p_prev = last.pose.p_cam_in_map;
  pushKeyframe(f, pose);
  for (const auto id : rejected) points_.erase(id);
  triangulateNew(window_.back(), rejected);
  adjustWindow();
  cull(f);
  const double dt = nsToSeconds(f.t_ns - t_prev);
  if (dt > 0.0) {
    velocity_map_ = (window_.back().pose.p_cam_in_map - p_prev) / dt;
    have_velocity_ = true;
    rememberSpeed();
  }
}

void KeyframeVo::rememberSpeed() {
  keyframe_speeds_.push_back(velocity_map_.norm());
  while (keyframe_speeds_.size() > kSpeedSteps) keyframe_speeds_.pop_front();
}

void KeyframeVo::triangulateNew(const Keyframe& kf, const std::vector<std::uint64_t>& rejected) {
  // Each new track from the oldest window keyframe that saw it: the longest baseline.
  std::map<std::size_t, std::vector<std::uint64_t>> by_source;
  for (const auto& [id, m] : kf.obs) {
    if (points_.count(id) || std::binary_search(rejected.begin(), rejected.end(), id)) continue;
    for (std::size_t k = 0; k + 1 < window_.size(); ++k)
      if (window_[k].obs.count(id)) {
        by_source[k].push_back(id);
        break;
      }
  }
  const Triangulator how = method_ == PeerMethod::kEssential5pt ? Triangulator::kOpenCv : Triangulator::kOpenGv;
  for (auto& [k, ids] : by_source) {
    std::sort(ids.begin(), ids.end());
    std::vector<Eigen::Vector3d> ma, mb;
    for (const auto id : ids) {
      ma.push_back(window_[k].obs.at(id));
      mb.push_back(kf.obs.at(id));
    }
    const auto X = triangulate(how, window_[k].pose, kf.pose, ma, mb, options_.triangulation);
    for (std::size_t i = 0; i < X.size(); ++i)
      if (X[i]) {
        points_[ids[i]] = *X[i];
        ++points_created_;
      }
  }
}

void KeyframeVo::adjustWindow() {
  // Points seen by at least two window keyframes (one view does not constrain a point).
  std::vector<std::uint64_t> ids;
  for (const auto& [id, p] : points_) {
    int seen = 0;
    for (const auto& kf : window_) seen += kf.obs.count(id) ? 1 : 0;
    if (seen >= 2) ids.push_back(id);
  }
  std::sort(ids.begin(), ids.end());
  // Cameras, oldest first: the retired keyframes that see any of those points (held), then the window.
  std::vector<const Keyframe*> covisible;
  for (const auto& kf : retired_)
    if (std::any_of(ids.begin(), ids.end(), [&](std::uint64_t id) { return kf.obs.count(id) > 0; }))
      covisible.push_back(&kf);
  const std::size_t w0 = covisible.size();  // the first window keyframe's camera index
  std::vector<BaCamera> cams(w0 + window_.size());
  for (std::size_t k = 0; k < w0; ++k) {
    cams[k].pose = covisible[k]->pose;
    cams[k].fixed = true;
    cams[k].t_s = nsToSeconds(covisible[k]->t_ns);
  }
  int fixed = std::min<int>(options_.bundle_adjustment.fixed_keyframes, static_cast<int>(window_.size()));
  // A young map (no more keyframes than are held) whose rotations the adjustment moves: hold only
  // its first keyframe, and the scale by the second (ORB-SLAM adjusts its two-view start likewise).
  // Holding them all kept the two-view rotation's error for good: essential5pt's first steps came
  // out 2 deg of yaw each on the synthetic bank (an error along the epipolar lines of a sideways
  // motion, which the essential matrix cannot see). Not where the rotations are the gyro's: there
  // is no such error to mend, and one held coordinate is a weak scale gauge (opengv2pt's map after
  // a loss on bohetherick seed 17524748903548872501 grew 93-fold with it).
  if (rotationsAdjusted() && fixed >= static_cast<int>(window_.size())) fixed = 1;
  // tamar: while the GPS is valid (the newest keyframe has a position prior, and so does the
  // window), the priors (the GPS track) hold the gauge themselves. From the first keyframe without
  // one, the oldest keyframes are held, as in the rest of the outage: the priors left at the
  // window's old end span only one to three keyframe baselines, the reprojection cost is flat in
  // scale, and the GPS track's error over that span (a few cm in 1.5-4.5 m) became the scale of
  // the whole map for the rest of the outage (docs/tamar.md, "The scale at the loss of the GPS").
  if (options_.position_prior_sigma_m > 0.0 && window_.back().p_prior.has_value() &&
      std::count_if(window_.begin(), window_.end(), [](const Keyframe& k) { return k.p_prior.has_value(); }) >= 2)
    fixed = 0;
  for (std::size_t k = 0; k < window_.size(); ++k) {
    BaCamera& cam = cams[w0 + k];
    cam.pose = window_[k].pose;
    cam.fixed = static_cast<int>(k) < fixed;
    cam.fixed_rotation = method_ == PeerMethod::kOpengv2pt;
    if (gyroEstimated()) cam.R_map_cam_gyro = window_[k].R_gyro_raw;
    cam.t_s = nsToSeconds(window_[k].t_ns);
    if (window_[k].p_prior && revise_prior_)
      if (const auto revised = revise_prior_(window_[k].t_ns)) window_[k].p_prior = revised;
    if (window_[k].p_prior) {
      cam.p_prior = R_map_world_ * *window_[k].p_prior + t_map_world_;
      cam.p_prior_sigma_m = options_.position_prior_sigma_m;
    }
  }
  if (fixed == 1 && window_.size() > 1) {
    // The scale gauge: the largest coordinate of the next keyframe's offset from the last held one.
    const Eigen::Vector3d d = window_[static_cast<std::size_t>(fixed)].pose.p_cam_in_map -
                              window_[static_cast<std::size_t>(fixed - 1)].pose.p_cam_in_map;
    Eigen::Index i = 0;
    d.cwiseAbs().maxCoeff(&i);
    cams[w0 + static_cast<std::size_t>(fixed)].fixed_coordinate = static_cast<int>(i);
  }
  std::vector<Eigen::Vector3d> pts;
  std::vector<BaObservation> obs;
  pts.reserve(ids.size());
  auto observe = [&](const Obs& seen, std::size_t camera, std::size_t j) {
    if (const auto it = seen.find(ids[j]); it != seen.end())
      obs.push_back({static_cast<int>(camera), static_cast<int>(j), it->second});
  };
  for (std::size_t j = 0; j < ids.size(); ++j) {
    pts.push_back(points_.at(ids[j]));
    for (std::size_t k = 0; k < w0; ++k) observe(covisible[k]->obs, k, j);
    for (std::size_t k = 0; k < window_.size(); ++k) observe(window_[k].obs, w0 + k, j);
  }
  std::vector<std::uint64_t> far_ids;
  BaHostedPoints far = farPointsUsed() ? collectFarPoints(cams, w0, far_ids) : BaHostedPoints{};
  bundleAdjust(cams, pts, obs, options_.bundle_adjustment, gyroEstimated() ? &gyro_bias_ : nullptr, &far);
  keepFarPoints(cams, w0, far, far_ids);
  for (std::size_t k = 0; k < window_.size(); ++k) {
    window_[k].pose = cams[w0 + k].pose;
    if (gyroEstimated() && window_[k].R_gyro) window_[k].R_gyro = cams[w0 + k].pose.R_map_cam;  // the adjusted attitude
    records_[window_[k].record].pose = cams[w0 + k].pose;
  }
  for (std::size_t j = 0; j < ids.size(); ++j) points_[ids[j]] = pts[j];
  last_window_ = {std::move(cams), std::move(pts), std::move(obs), std::move(far)};
}

BaHostedPoints KeyframeVo::collectFarPoints(const std::vector<BaCamera>& cams, std::size_t w0,
                                            std::vector<std::uint64_t>& ids) const {
  // Tracks no map point holds, seen by two or more window keyframes (oldest first: the host is the first).
  std::map<std::uint64_t, std::vector<std::size_t>> seen;
  for (std::size_t k = 0; k < window_.size(); ++k)
    for (const auto& [id, m] : window_[k].obs)
      if (!points_.count(id) && !far_rejected_.count(id)) seen[id].push_back(k);
  const double cos_max = std::cos(options_.triangulation.min_parallax_deg / kRadToDeg);
  BaHostedPoints far;
  for (const auto& [id, ks] : seen) {
    if (ks.size() < 2) continue;
    const Keyframe& host = window_[ks.front()];
    const Eigen::Vector3d& m_host = host.obs.at(id);
    const Eigen::Vector3d ray_host = cams[w0 + ks.front()].pose.R_map_cam * m_host.normalized();
    // Far: every view's ray within the triangulation's parallax of the host's (a nearer track that
    // was not triangulated is an outlier, not a far point).
    const bool is_far = std::all_of(ks.begin() + 1, ks.end(), [&](std::size_t k) {
      return (cams[w0 + k].pose.R_map_cam * window_[k].obs.at(id).normalized()).dot(ray_host) >= cos_max;
    });
    if (!is_far) continue;
    BaHostedPoint hp;
    hp.host = static_cast<int>(w0 + ks.front());
    hp.m_host = m_host;
    if (const auto it = far_.find(id); it != far_.end()) {
      if (it->second.host_record == host.record) hp.inverse_depth = it->second.inverse_depth;
      else if (it->second.inverse_depth > 0.0)  // re-hosted (its host left the window): the same point
        hp.inverse_depth = 1.0 / std::max((it->second.p_in_map - cams[w0 + ks.front()].pose.p_cam_in_map).norm(), 1e-9);
    }
    const int j = static_cast<int>(far.points.size());
    far.points.push_back(hp);
    for (std::size_t i = 1; i < ks.size(); ++i)
      far.observations.push_back({static_cast<int>(w0 + ks[i]), j, window_[ks[i]].obs.at(id)});
    ids.push_back(id);
  }
  return far;
}

void KeyframeVo::keepFarPoints(const std::vector<BaCamera>& cams, std::size_t w0, const BaHostedPoints& far,
                               const std::vector<std::uint64_t>& ids) {
  // A far point that reprojects badly after the adjustment is an outlier track: refused while the
  // window holds it (cull).
  std::vector<char> bad(far.points.size(), 0);
  for (const auto& ob : far.observations) {
    const auto& hp = far.points[static_cast<std::size_t>(ob.point)];
    const MapPose& h = cams[static_cast<std::size_t>(hp.host)].pose;
    const MapPose& c = cams[static_cast<std::size_t>(ob.camera)].pose;
    const Eigen::Vector3d d = h.R_map_cam * hp.m_host.normalized() + hp.inverse_depth * (h.p_cam_in_map - c.p_cam_in_map);
    const Eigen::Vector3d x = c.R_map_cam.transpose() * d;
    const double e = x.z() > 1e-12 ? options_.absolute.focal_px * (x.head<2>() / x.z() - ob.m.head<2>() / ob.m.z()).norm()
                                   : std::numeric_limits<double>::infinity();
    // Judged only where the adjustment could move a camera: between held keyframes a far point
    // also carries their two-view rotation error, which is the gauge's, not the track's.
    const bool free = !cams[static_cast<std::size_t>(hp.host)].fixed || !cams[static_cast<std::size_t>(ob.camera)].fixed;
    if (free && !(e <= options_.max_reprojection_px)) bad[static_cast<std::size_t>(ob.point)] = 1;
  }
  for (std::size_t j = 0; j < ids.size(); ++j) {
    if (bad[j]) {
      far_.erase(ids[j]);
      far_rejected_.insert(ids[j]);
      continue;
    }
    const auto& hp = far.points[j];
    const MapPose& h = cams[static_cast<std::size_t>(hp.host)].pose;
    FarPoint fp;
    fp.host_record = window_[static_cast<std::size_t>(hp.host) - w0].record;
    fp.inverse_depth = hp.inverse_depth;
    if (hp.inverse_depth > 0.0) fp.p_in_map = h.p_cam_in_map + h.R_map_cam * hp.m_host.normalized() / hp.inverse_depth;
    far_[ids[j]] = fp;
  }
}

void KeyframeVo::cull(const Frame& f) {
  // A map point lives while its track does and while it reprojects in every window keyframe.
  for (auto it = points_.begin(); it != points_.end();) {
    bool bad = !f.obs.count(it->first);
    for (std::size_t k = 0; k < window_.size() && !bad; ++k)
      if (const auto o = window_[k].obs.find(it->first); o != window_[k].obs.end())
        bad = !(reprojectionErrorPx(window_[k].pose, it->second, o->second, options_.absolute.focal_px) <=
                options_.max_reprojection_px);
    it = bad ? points_.erase(it) : std::next(it);
  }
  // A far point's warm start lives while its track does; a refused track stays refused while any
  // window keyframe holds an observation of it.
  for (auto it = far_.begin(); it != far_.end();) it = f.obs.count(it->first) ? std::next(it) : far_.erase(it);
  for (auto it = far_rejected_.begin(); it != far_rejected_.end();) {
    const bool held = std::any_of(window_.begin(), window_.end(), [&](const Keyframe& kf) { return kf.obs.count(*it) > 0; });
    it = held ? std::next(it) : far_rejected_.erase(it);
  }
}

}  // namespace tamar::peers
