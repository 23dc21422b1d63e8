#include "tamar/estimator/visual_odometry.hpp"

#include <opencv2/core.hpp>

#include "tamar/estimator/gps_anchor.hpp"
#include "tamar/estimator/percentile.hpp"
#include "tamar/estimator/water_mask.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "tamar/estimator/epipolar.hpp"
#include "tamar/estimator/point_map.hpp"
#include "tamar/estimator/so3.hpp"
#include "tamar/estimator/translation_solver.hpp"

namespace tamar {
namespace {
constexpr double kDeg = M_PI / 180.0;
using Clock = std::chrono::steady_clock;
double msBetween(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }
}  // namespace

void VoOptions::validate() const {
  auto bad = [](const std::string& f, const std::string& why) {
    throw std::invalid_argument("VoOptions." + f + " " + why);
  };
  camera.validate();
  orientation.validate();
  tracker.validate();
  mlesac.validate();
  refiner.validate();
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.cols != camera.width_px || mask.rows != camera.height_px))
    bad("mask", "must be CV_8UC1 of the camera's size");
  if (R_world_imu_initial && std::abs(R_world_imu_initial->determinant() - 1.0) > 1e-6)
    bad("R_world_imu_initial", "must be a rotation (det +1)");
  if (std::abs(R_body_imu.determinant() - 1.0) > 1e-6) bad("R_body_imu", "must be a rotation (det +1)");
  if (!(min_heading_speed_mps >= 0.0)) bad("min_heading_speed_mps", "must be >= 0");
  if (!(gps_timeout_s > 0.0)) bad("gps_timeout_s", "must be > 0");
  if (!(water_mask_below_horizon_deg <= 45.0)) bad("water_mask_below_horizon_deg", "must be <= 45 (<= 0: off)");
  if (gps_smoothing_fixes < 1 || gps_smoothing_fixes > 30) bad("gps_smoothing_fixes", "must be in [1, 30]");
  if (!(gps_smoothing_window_s >= 0.0)) bad("gps_smoothing_window_s", "must be >= 0");
  if (!(min_parallax_deg >= 0.0)) bad("min_parallax_deg", "must be >= 0");
  if (min_inliers < 3) bad("min_inliers", "must be >= 3");
  if (min_tracks < 3) bad("min_tracks", "must be >= 3");
  if (!(bearing_sigma_rad > 0.0)) bad("bearing_sigma_rad", "must be > 0");
  if (!(motion_prior_sigma_m > 0.0)) bad("motion_prior_sigma_m", "must be > 0");
  if (velocity_smoothing_fixes < 1) bad("velocity_smoothing_fixes", "must be >= 1");
  if (!std::isfinite(height_sigma_m)) bad("height_sigma_m", "must be finite (<= 0 turns it off)");
  if (!(along_track_sigma_m > 0.0)) bad("along_track_sigma_m", "must be > 0");
  if (refine_window < 2 || refine_window > tracker.max_track_frames) bad("refine_window", "must be in [2, tracker.max_track_frames]");
  if (!(static_window_s > 0.0)) bad("static_window_s", "must be > 0");
  if (!(static_gyro_std_radps > 0.0)) bad("static_gyro_std_radps", "must be > 0");
  if (!(static_accel_std_mps2 > 0.0)) bad("static_accel_std_mps2", "must be > 0");
  if (!(max_map_depth_m > 0.0)) bad("max_map_depth_m", "must be > 0");
  frontEnd().validate();  // the front end's own fields (the gravity filter's), named as there
}

FrontEndOptions VoOptions::frontEnd() const {
  FrontEndOptions f;
  f.orientation = orientation;
  f.R_world_imu_initial = R_world_imu_initial;
  f.R_body_imu = R_body_imu;
  f.min_heading_speed_mps = min_heading_speed_mps;
  f.gps_timeout_s = gps_timeout_s;
  f.velocity_smoothing_fixes = velocity_smoothing_fixes;
  f.gps_smoothing_fixes = gps_smoothing_fixes;
  f.gps_smoothing_window_s = gps_smoothing_window_s;
  f.estimate_gyro_bias = estimate_gyro_bias;
  f.static_window_s = static_window_s;
  f.static_gyro_std_radps = static_gyro_std_radps;
  f.static_accel_std_mps2 = static_accel_std_mps2;
  f.gravity_time_constant_s = gravity_time_constant_s;
  f.gravity_max_deviation_mps2 = gravity_max_deviation_mps2;
  return f;
}

VisualOdometry::VisualOdometry(VoOptions options)
    : options_((options.validate(), options)),
      front_(options_.frontEnd()),
      tracker_(options_.camera, options_.tracker),
      mlesac_(options_.mlesac),
      refiner_(options_.refiner) {
  if (options_.water_mask_below_horizon_deg > 0.0) water_mask_.emplace(options_.camera, options_.water_mask_below_horizon_deg);
}

VoStats VisualOdometry::stats() const {
  VoStats s = stats_;
  const FrontEndStats& f = front_.stats();
  s.invalid_imu = f.invalid_imu;
  s.out_of_order += f.imu_out_of_order + f.gps_out_of_order;
  s.gps_invalid = f.gps_invalid;
  s.bias_updates = f.bias_updates;
  return s;
}

void VisualOdometry::addImu(const ImuSample& s) { front_.addImu(s); }

void VisualOdometry::addGps(const GpsFix& fix, const Eigen::Vector3d& p) {
  if (front_.addGps(fix, p).heading_aligned) {
    views_.clear();  // orientations stored before the alignment are in the old world
    tracker_.reset();
    prev_R_world_cam_.reset();
  }
}

PoseEstimate VisualOdometry::emit(TimeNs t, const Eigen::Matrix3d& R, const Eigen::Vector3d& p, TrackingStatus st,
                                  const PoseQuality& q) {
  PoseEstimate e;
  e.t_ns = t;
  e.T_world_cam.linear() = R;
  e.T_world_cam.translation() = p;
  e.status = st;
  e.quality = q;
  e.quality.inliers = std::min(e.quality.inliers, e.quality.tracks);
  last_pose_ = e;
  if (st != TrackingStatus::kInitialising) have_pose_ = true;
  return e;
}

std::optional<PoseEstimate> VisualOdometry::rejectFrame(const CameraFrame& frame) {
  const Eigen::Matrix3d R_last = last_pose_.T_world_cam.linear();
  const Eigen::Vector3d p_last = last_pose_.T_world_cam.translation();
  std::string why;
  if (!frame.valid(&why) || frame.image.cols != options_.camera.width_px || frame.image.rows != options_.camera.height_px) {
    ++stats_.bad_frames;
    return emit(frame.t_ns, R_last, p_last, TrackingStatus::kLost, {});
  }
  if (frame.t_ns <= last_frame_t_) {
    ++stats_.out_of_order;
    return emit(frame.t_ns, R_last, p_last, TrackingStatus::kLost, {});
  }
  return std::nullopt;
}

const std::vector<Track>& VisualOdometry::trackFeatures(const CameraFrame& frame, const Eigen::Matrix3d& R_wc) {
  cv::Mat grey;
  if (frame.image.channels() == 3) cv::cvtColor(frame.image, grey, cv::COLOR_BGR2GRAY);
  else grey = frame.image;
  std::optional<Eigen::Matrix3d> R_cur_prev;
  if (prev_R_world_cam_) R_cur_prev = R_wc.transpose() * *prev_R_world_cam_;
  cv::Mat mask = options_.mask;
  if (water_mask_) {
    // Beyond the paper: keep features off the water (its texture moves with the waves).
    const cv::Mat water = water_mask_->mask(R_wc);
    if (mask.empty()) {
      mask = water;
    } else {
      cv::bitwise_and(mask, water, mask);
    }
  }
  const auto& tracks = tracker_.track(grey, R_cur_prev, mask);
  prev_R_world_cam_ = R_wc;
  return tracks;
}

void VisualOdometry::gatherCorrespondences(const std::vector<Track>& tracks, FrameSolve& f) const {
  // Correspondences whose home view has a known pose.
  for (const auto& v : views_) f.known.push_back({v.R_world_cam, v.p_cam_in_world});
  for (const auto& tr : tracks) {
    if (tr.age < 1) continue;
    for (std::size_t k = 0; k < views_.size(); ++k) {
      if (views_[k].frame_index != tr.home_frame) continue;
      f.corrs.push_back({tr.m_home, tr.m_cur, static_cast<int>(k)});
      f.parallax_rad.push_back(std::abs(parallaxAngle(views_[k].R_world_cam.transpose() * f.R_world_cam, f.corrs.back())));
      break;
    }
  }
  f.q.tracks = static_cast<int>(f.corrs.size());
  f.inlier.assign(f.corrs.size(), 0);
}

void VisualOdometry::predict(FrameSolve& f) {
  // Constant-velocity prediction (the shared front end's dead-reckoned motion prior): its speed
  // is the GPS speed over ground (the paper's scale), its direction the gyro heading plus the
  // crab angle of the last fixes. Steps of the VO itself are not fed back: one bad frame would
  // otherwise turn the prior and every later frame with it.
  f.p_pred = views_.empty() ? last_pose_.T_world_cam.translation() : views_.back().p_cam_in_world;
  bool hold_height = false;
  if (views_.size() >= 2) {
    const View& last_view = views_.back();
    MotionPriorInput in;
    in.p_prev_cam_in_world = last_view.p_cam_in_world;
    in.t_prev_ns = last_view.t_ns;
    in.prev_gps_anchored = last_view.gps_anchored;
    in.t_ns = f.t_ns;
    in.R_world_cam = f.R_world_cam;
    in.hold_height = options_.height_sigma_m > 0.0;
    const MotionPrior mp = front_.predict(in);
    f.p_pred = mp.p_pred_cam_in_world;
    if (mp.v_dir_world) v_dir_world_ = mp.v_dir_world;
    hold_height = mp.height_held;
  }
  f.prior = !v_dir_world_ ? PositionPrior::isotropic(f.p_pred, options_.motion_prior_sigma_m)
            : hold_height ? PositionPrior::boat(f.p_pred, *v_dir_world_, options_.along_track_sigma_m,
                                                options_.motion_prior_sigma_m, options_.height_sigma_m)
                          : PositionPrior::alongTrack(f.p_pred, *v_dir_world_, options_.along_track_sigma_m,
                                                      options_.motion_prior_sigma_m);
}

void VisualOdometry::anchor(const Eigen::Vector3d& p_gps, FrameSolve& f) {
  if (had_vo_only_frames_) {
    ++stats_.reanchors;
    stats_.last_reanchor_jump_m = (p_gps - f.p_pred).norm();
    had_vo_only_frames_ = false;
  }
  f.cur.p_cam_in_world = p_gps;
  f.cur.gps_anchored = true;
  f.status = TrackingStatus::kGpsAnchored;
  // Quality: how many features agree with the anchored pose (eq. 15 angle below the cut-off).
  for (std::size_t i = 0; i < f.corrs.size(); ++i) {
    const KnownView& h = f.known[static_cast<std::size_t>(f.corrs[i].home)];
    const Eigen::Vector3d b_home = h.R_world_cam.transpose() * (f.cur.p_cam_in_world - h.p_cam_in_world);
    const double c =
        epipolarPlaneCosine(f.corrs[i].m_home, h.R_world_cam.transpose() * f.R_world_cam, f.corrs[i].m_cur, b_home);
    f.inlier[i] = std::acos(std::clamp(c, -1.0, 1.0)) < options_.mlesac.cutoff_deg * kDeg ? 1 : 0;
  }
}

void VisualOdometry::solve(FrameSolve& f) {
  if (static_cast<int>(f.corrs.size()) < options_.min_tracks) {
    f.cur.p_cam_in_world = views_.back().p_cam_in_world;
    f.status = TrackingStatus::kLost;
    had_vo_only_frames_ = true;
    return;
  }
  if (lowerPercentile(f.parallax_rad, 0.9, 0.0) < options_.min_parallax_deg * kDeg) {
    // No parallax (pure rotation, or everything at infinity): no translation is invented.
    f.cur.p_cam_in_world = views_.back().p_cam_in_world;
    f.status = TrackingStatus::kDegraded;
    ++stats_.degenerate_frames;
    had_vo_only_frames_ = true;
    return;
  }
  had_vo_only_frames_ = true;
  const MlesacResult res = solveTranslation(f);
  if (!res.ok) {
    f.cur.p_cam_in_world = f.p_pred;
    f.status = TrackingStatus::kDegraded;
    return;
  }
  f.inlier = res.inlier;
  f.q.condition_number = res.condition_number;
  f.status = res.inliers >= options_.min_inliers ? TrackingStatus::kTracking : TrackingStatus::kDegraded;
  if (options_.refine && views_.size() >= 2) refine(f);
}

MlesacResult VisualOdometry::solveTranslation(FrameSolve& f) {
  int homes_used = 0;
  {
    std::vector<char> used(views_.size(), 0);
    for (const auto& c : f.corrs) used[static_cast<std::size_t>(c.home)] = 1;
    homes_used = static_cast<int>(std::count(used.begin(), used.end(), 1));
  }
  MlesacResult res;
  if (views_.size() == 1 || homes_used == 1) {
    // First pair (homogeneous): direction by SVD + cheirality vote, length = speed * dt.
    const View& hv = views_[static_cast<std::size_t>(f.corrs.front().home)];
    res = mlesac_.estimateDirection(hv.R_world_cam.transpose() * f.R_world_cam, f.corrs, options_.min_parallax_deg * kDeg);
    const double len = front_.speedOverGroundMps() * nsToSeconds(f.t_ns - hv.t_ns);
    if (res.ok && len > 0.0) f.cur.p_cam_in_world = hv.p_cam_in_world + hv.R_world_cam * res.b_home_unit * len;
    else res.ok = false;
  } else {
    const auto rows = buildTranslationRows(f.known, f.R_world_cam, f.corrs, f.p_pred, options_.bearing_sigma_rad,
                                           options_.bearing_sigma_rad);
    res = mlesac_.estimate(f.known, f.R_world_cam, f.corrs, rows, f.prior);
    if (res.ok) f.cur.p_cam_in_world = res.p_cur_in_world;
  }
  return res;
}

void VisualOdometry::refine(FrameSolve& f) {
  // Eq. 16 over the last `refine_window` views: older and GPS-anchored views are fixed.
  std::vector<RefinementView> rv;
  const std::size_t first_free = views_.size() + 1 >= static_cast<std::size_t>(options_.refine_window)
                                     ? views_.size() + 1 - static_cast<std::size_t>(options_.refine_window) + 1
                                     : 1;
  for (std::size_t k = 0; k < views_.size(); ++k) {
    RefinementView v;
    v.R_world_cam = v.R_world_cam_prior = views_[k].R_world_cam;
    v.p_cam_in_world = views_[k].p_cam_in_world;
    v.fixed = k < first_free || views_[k].gps_anchored;
    v.p_prior = views_[k].p_cam_in_world;
    v.p_prior_sqrt_information = f.prior.sqrt_information;
    rv.push_back(v);
  }
  RefinementView vc;
  vc.R_world_cam = vc.R_world_cam_prior = f.R_world_cam;
  vc.p_cam_in_world = f.cur.p_cam_in_world;
  vc.p_prior = f.p_pred;
  vc.p_prior_sqrt_information = f.prior.sqrt_information;
  rv.push_back(vc);
  const int cur_idx = static_cast<int>(rv.size()) - 1;
  std::vector<RefinementObservation> obs;
  for (std::size_t i = 0; i < f.corrs.size(); ++i)
    if (f.inlier[i]) obs.push_back({f.corrs[i].home, cur_idx, f.corrs[i].m_home, f.corrs[i].m_cur});
  for (std::size_t k = first_free; k < views_.size(); ++k) {
    if (views_[k].gps_anchored) continue;
    for (const auto& so : views_[k].inliers)
      for (std::size_t j = 0; j < views_.size(); ++j)
        if (views_[j].frame_index == so.home_frame && j != k)
          obs.push_back({static_cast<int>(j), static_cast<int>(k), so.m_home, so.m_cur});
  }
  const auto c0 = Clock::now();
  const auto rr = refiner_.refine(rv, obs);
  f.refinement_ms = msBetween(c0, Clock::now());
  if (!rr.ok) return;
  for (std::size_t k = 0; k < views_.size(); ++k) {
    if (rv[k].fixed) continue;
    views_[k].p_cam_in_world = rv[k].p_cam_in_world;
    views_[k].R_world_cam = rv[k].R_world_cam;
  }
  f.cur.p_cam_in_world = rv.back().p_cam_in_world;
  f.cur.R_world_cam = rv.back().R_world_cam;
}

void VisualOdometry::keepInliers(FrameSolve& f) {
  // Quality, stored inliers, map points.
  std::vector<double> inlier_parallax;
  for (std::size_t i = 0; i < f.corrs.size(); ++i) {
    if (!f.inlier[i]) continue;
    ++f.q.inliers;
    inlier_parallax.push_back(f.parallax_rad[i]);
    const View& h = views_[static_cast<std::size_t>(f.corrs[i].home)];
    f.cur.inliers.push_back({h.frame_index, f.corrs[i].m_home, f.corrs[i].m_cur});
    if (options_.collect_map_points && f.status != TrackingStatus::kDegraded && f.status != TrackingStatus::kLost) {
      const auto X = triangulateMidpoint(h.p_cam_in_world, h.R_world_cam * f.corrs[i].m_home, f.cur.p_cam_in_world,
                                         f.cur.R_world_cam * f.corrs[i].m_cur);
      if (X && (*X - f.cur.p_cam_in_world).norm() < options_.max_map_depth_m && map_points_.size() < kMaxMapPoints)
        map_points_.push_back(*X);
    }
  }
  f.q.parallax_deg = lowerPercentile(inlier_parallax, 0.5, 0.0) / kDeg;
}

PoseEstimate VisualOdometry::record(FrameSolve& f) {
  const Eigen::Vector3d p_out = f.cur.p_cam_in_world;
  const Eigen::Matrix3d R_out = f.cur.R_world_cam;
  views_.push_back(std::move(f.cur));
  while (static_cast<int>(views_.size()) > options_.tracker.max_track_frames) views_.pop_front();
  return emit(f.t_ns, R_out, p_out, f.status, f.q);
}

PoseEstimate VisualOdometry::addFrame(const CameraFrame& frame) {
  ++stats_.frames;
  if (auto rejected = rejectFrame(frame)) return *rejected;
  last_frame_t_ = frame.t_ns;
  const TimeNs t = frame.t_ns;
  const Eigen::Vector3d p_last = last_pose_.T_world_cam.translation();
  const auto R_opt = front_.cameraOrientationAt(t);
  if (!R_opt || !front_.ready()) {
    tracker_.reset();
    views_.clear();
    prev_R_world_cam_.reset();
    return emit(t, R_opt ? *R_opt : last_pose_.T_world_cam.linear(), p_last, TrackingStatus::kInitialising, {});
  }
  FrameSolve f;
  f.t_ns = t;
  f.R_world_cam = *R_opt;
  timings_ = {};
  const auto c0 = Clock::now();
  const auto& tracks = trackFeatures(frame, f.R_world_cam);
  const auto c1 = Clock::now();
  timings_.tracking_ms = msBetween(c0, c1);
  gatherCorrespondences(tracks, f);
  f.cur.frame_index = tracker_.frameIndex();
  f.cur.t_ns = t;
  f.cur.R_world_cam = f.R_world_cam;
  predict(f);
  if (const auto gps_p = front_.anchor(t)) {
    anchor(*gps_p, f);
  } else if (views_.empty()) {
    if (!have_pose_) return emit(t, f.R_world_cam, p_last, TrackingStatus::kInitialising, f.q);
    f.cur.p_cam_in_world = p_last;  // restart from the last known position
    f.status = TrackingStatus::kDegraded;
  } else {
    solve(f);
  }
  keepInliers(f);
  timings_.refinement_ms = f.refinement_ms;
  timings_.solving_ms = msBetween(c1, Clock::now()) - timings_.refinement_ms;
  return record(f);
}

}  // namespace tamar
