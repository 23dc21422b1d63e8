#include "tamar/estimator/visual_odometry.hpp"

#include <opencv2/core.hpp>

#include "tamar/estimator/gps_anchor.hpp"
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

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}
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
  return f;
}

VisualOdometry::VisualOdometry(VoOptions options)
    : options_((options.validate(), options)),
      front_(options_.frontEnd()),
      tracker_(options_.camera, options_.tracker),
      mlesac_(options_.mlesac),
      refiner_(options_.refiner) {}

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

PoseEstimate VisualOdometry::addFrame(const CameraFrame& frame) {
  ++stats_.frames;
  PoseQuality q;
  const Eigen::Matrix3d R_last = last_pose_.T_world_cam.linear();
  const Eigen::Vector3d p_last = last_pose_.T_world_cam.translation();
  std::string why;
  if (!frame.valid(&why) || frame.image.cols != options_.camera.width_px || frame.image.rows != options_.camera.height_px) {
    ++stats_.bad_frames;
    return emit(frame.t_ns, R_last, p_last, TrackingStatus::kLost, q);
  }
  if (frame.t_ns <= last_frame_t_) {
    ++stats_.out_of_order;
    return emit(frame.t_ns, R_last, p_last, TrackingStatus::kLost, q);
  }
  last_frame_t_ = frame.t_ns;
  const TimeNs t = frame.t_ns;
  cv::Mat grey;
  if (frame.image.channels() == 3) cv::cvtColor(frame.image, grey, cv::COLOR_BGR2GRAY);
  else grey = frame.image;

  const auto R_opt = front_.cameraOrientationAt(t);
  if (!R_opt || !front_.ready()) {
    tracker_.reset();
    views_.clear();
    prev_R_world_cam_.reset();
    return emit(t, R_opt ? *R_opt : R_last, p_last, TrackingStatus::kInitialising, q);
  }
  const Eigen::Matrix3d R_wc = *R_opt;
  std::optional<Eigen::Matrix3d> R_cur_prev;
  if (prev_R_world_cam_) R_cur_prev = R_wc.transpose() * *prev_R_world_cam_;
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  timings_ = {};
  const auto c0 = Clock::now();
  cv::Mat mask = options_.mask;
  if (options_.water_mask_below_horizon_deg > 0.0) {
    // Beyond the paper: keep features off the water (its texture moves with the waves).
    const cv::Mat water = belowHorizonMask(options_.camera, R_wc, options_.water_mask_below_horizon_deg);
    if (mask.empty()) {
      mask = water;
    } else {
      cv::bitwise_and(mask, water, mask);
    }
  }
  const auto& tracks = tracker_.track(grey, R_cur_prev, mask);
  const auto c1 = Clock::now();
  timings_.tracking_ms = ms(c0, c1);
  Clock::time_point c_ref0 = c1, c_ref1 = c1;
  prev_R_world_cam_ = R_wc;
  const std::int64_t fi = tracker_.frameIndex();

  // Correspondences whose home view has a known pose.
  std::vector<KnownView> kv;
  for (const auto& v : views_) kv.push_back({v.R_world_cam, v.p_cam_in_world});
  std::vector<Correspondence> corrs;
  std::vector<double> parallax;
  for (const auto& tr : tracks) {
    if (tr.age < 1) continue;
    for (std::size_t k = 0; k < views_.size(); ++k) {
      if (views_[k].frame_index != tr.home_frame) continue;
      corrs.push_back({tr.m_home, tr.m_cur, static_cast<int>(k)});
      parallax.push_back(std::abs(parallaxAngle(views_[k].R_world_cam.transpose() * R_wc, corrs.back())));
      break;
    }
  }
  q.tracks = static_cast<int>(corrs.size());
  const double p90 = percentile(parallax, 0.9);

  View cur;
  cur.frame_index = fi;
  cur.t_ns = t;
  cur.R_world_cam = R_wc;
  TrackingStatus status = TrackingStatus::kTracking;
  std::vector<char> inlier(corrs.size(), 0);

  // Constant-velocity prediction (the shared front end's dead-reckoned motion prior): its speed
  // is the GPS speed over ground (the paper's scale), its direction the gyro heading plus the
  // crab angle of the last fixes. Steps of the VO itself are not fed back: one bad frame would
  // otherwise turn the prior and every later frame with it.
  Eigen::Vector3d p_pred = views_.empty() ? p_last : views_.back().p_cam_in_world;
  bool hold_height = false;
  if (views_.size() >= 2) {
    const View& b = views_.back();
    MotionPriorInput in;
    in.p_prev_cam_in_world = b.p_cam_in_world;
    in.t_prev_ns = b.t_ns;
    in.prev_gps_anchored = b.gps_anchored;
    in.t_ns = t;
    in.R_world_cam = R_wc;
    in.hold_height = options_.height_sigma_m > 0.0;
    const MotionPrior mp = front_.predict(in);
    p_pred = mp.p_pred_cam_in_world;
    if (mp.v_dir_world) v_dir_world_ = mp.v_dir_world;
    hold_height = mp.height_held;
  }
  const PositionPrior prior =
      !v_dir_world_ ? PositionPrior::isotropic(p_pred, options_.motion_prior_sigma_m)
      : hold_height ? PositionPrior::boat(p_pred, *v_dir_world_, options_.along_track_sigma_m,
                                          options_.motion_prior_sigma_m, options_.height_sigma_m)
                    : PositionPrior::alongTrack(p_pred, *v_dir_world_, options_.along_track_sigma_m,
                                                options_.motion_prior_sigma_m);

  if (const auto gps_p = front_.anchor(t)) {
    if (had_vo_only_frames_) {
      ++stats_.reanchors;
      stats_.last_reanchor_jump_m = (*gps_p - p_pred).norm();
      had_vo_only_frames_ = false;
    }
    cur.p_cam_in_world = *gps_p;
    cur.gps_anchored = true;
    status = TrackingStatus::kGpsAnchored;
    // Quality: how many features agree with the anchored pose (eq. 15 angle below the cut-off).
    for (std::size_t i = 0; i < corrs.size(); ++i) {
      const KnownView& h = kv[static_cast<std::size_t>(corrs[i].home)];
      const Eigen::Vector3d b = h.R_world_cam.transpose() * (cur.p_cam_in_world - h.p_cam_in_world);
      const double c = epipolarPlaneCosine(corrs[i].m_home, h.R_world_cam.transpose() * R_wc, corrs[i].m_cur, b);
      inlier[i] = std::acos(std::clamp(c, -1.0, 1.0)) < options_.mlesac.cutoff_deg * kDeg ? 1 : 0;
    }
  } else if (views_.empty()) {
    if (!have_pose_) return emit(t, R_wc, p_last, TrackingStatus::kInitialising, q);
    cur.p_cam_in_world = p_last;  // restart from the last known position
    status = TrackingStatus::kDegraded;
  } else if (static_cast<int>(corrs.size()) < options_.min_tracks) {
    cur.p_cam_in_world = views_.back().p_cam_in_world;
    status = TrackingStatus::kLost;
    had_vo_only_frames_ = true;
  } else if (p90 < options_.min_parallax_deg * kDeg) {
    // No parallax (pure rotation, or everything at infinity): no translation is invented.
    cur.p_cam_in_world = views_.back().p_cam_in_world;
    status = TrackingStatus::kDegraded;
    ++stats_.degenerate_frames;
    had_vo_only_frames_ = true;
  } else {
    had_vo_only_frames_ = true;
    int homes_used = 0;
    {
      std::vector<char> used(views_.size(), 0);
      for (const auto& c : corrs) used[static_cast<std::size_t>(c.home)] = 1;
      homes_used = static_cast<int>(std::count(used.begin(), used.end(), 1));
    }
    MlesacResult res;
    if (views_.size() == 1 || homes_used == 1) {
      // First pair (homogeneous): direction by SVD + cheirality vote, length = speed * dt.
      const int h = corrs.front().home;
      const View& hv = views_[static_cast<std::size_t>(h)];
      res = mlesac_.estimateDirection(hv.R_world_cam.transpose() * R_wc, corrs, options_.min_parallax_deg * kDeg);
      const double len = front_.speedOverGroundMps() * nsToSeconds(t - hv.t_ns);
      if (res.ok && len > 0.0) cur.p_cam_in_world = hv.p_cam_in_world + hv.R_world_cam * res.b_home_unit * len;
      else res.ok = false;
    } else {
      const auto rows = buildTranslationRows(kv, R_wc, corrs, p_pred, options_.bearing_sigma_rad, options_.bearing_sigma_rad);
      res = mlesac_.estimate(kv, R_wc, corrs, rows, prior);
      if (res.ok) cur.p_cam_in_world = res.p_cur_in_world;
    }
    if (!res.ok) {
      cur.p_cam_in_world = p_pred;
      status = TrackingStatus::kDegraded;
    } else {
      inlier = res.inlier;
      q.condition_number = res.condition_number;
      status = res.inliers >= options_.min_inliers ? TrackingStatus::kTracking : TrackingStatus::kDegraded;
      if (options_.refine && views_.size() >= 2) {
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
          v.p_prior_sqrt_information = prior.sqrt_information;
          rv.push_back(v);
        }
        RefinementView vc;
        vc.R_world_cam = vc.R_world_cam_prior = R_wc;
        vc.p_cam_in_world = cur.p_cam_in_world;
        vc.p_prior = p_pred;
        vc.p_prior_sqrt_information = prior.sqrt_information;
        rv.push_back(vc);
        const int cur_idx = static_cast<int>(rv.size()) - 1;
        std::vector<RefinementObservation> obs;
        for (std::size_t i = 0; i < corrs.size(); ++i)
          if (inlier[i]) obs.push_back({corrs[i].home, cur_idx, corrs[i].m_home, corrs[i].m_cur});
        for (std::size_t k = first_free; k < views_.size(); ++k) {
          if (views_[k].gps_anchored) continue;
          for (const auto& so : views_[k].inliers)
            for (std::size_t j = 0; j < views_.size(); ++j)
              if (views_[j].frame_index == so.home_frame && j != k)
                obs.push_back({static_cast<int>(j), static_cast<int>(k), so.m_home, so.m_cur});
        }
        c_ref0 = Clock::now();
        const auto rr = refiner_.refine(rv, obs);
        c_ref1 = Clock::now();
        if (rr.ok) {
          for (std::size_t k = 0; k < views_.size(); ++k) {
            if (rv[k].fixed) continue;
            views_[k].p_cam_in_world = rv[k].p_cam_in_world;
            views_[k].R_world_cam = rv[k].R_world_cam;
          }
          cur.p_cam_in_world = rv.back().p_cam_in_world;
          cur.R_world_cam = rv.back().R_world_cam;
        }
      }
    }
  }

  // Quality, stored inliers, map points.
  std::vector<double> inlier_parallax;
  for (std::size_t i = 0; i < corrs.size(); ++i) {
    if (!inlier[i]) continue;
    ++q.inliers;
    inlier_parallax.push_back(parallax[i]);
    const View& h = views_[static_cast<std::size_t>(corrs[i].home)];
    cur.inliers.push_back({h.frame_index, corrs[i].m_home, corrs[i].m_cur});
    if (options_.collect_map_points && status != TrackingStatus::kDegraded && status != TrackingStatus::kLost) {
      const auto X = triangulateMidpoint(h.p_cam_in_world, h.R_world_cam * corrs[i].m_home, cur.p_cam_in_world,
                                         cur.R_world_cam * corrs[i].m_cur);
      if (X && (*X - cur.p_cam_in_world).norm() < options_.max_map_depth_m && map_points_.size() < 500000)
        map_points_.push_back(*X);
    }
  }
  q.parallax_deg = percentile(inlier_parallax, 0.5) / kDeg;
  timings_.refinement_ms = ms(c_ref0, c_ref1);
  timings_.solving_ms = ms(c1, Clock::now()) - timings_.refinement_ms;
  const Eigen::Vector3d p_out = cur.p_cam_in_world;
  const Eigen::Matrix3d R_out = cur.R_world_cam;
  views_.push_back(std::move(cur));
  while (static_cast<int>(views_.size()) > options_.tracker.max_track_frames) views_.pop_front();
  return emit(t, R_out, p_out, status, q);
}

}  // namespace tamar
