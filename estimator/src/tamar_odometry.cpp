#include "tamar/estimator/tamar_odometry.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "tamar/estimator/water_mask.hpp"

namespace tamar {
namespace {
constexpr double kDeg = M_PI / 180.0;
constexpr int kP = 0, kV = 3, kPsi = 6, kBeta = 7;

Eigen::Matrix3d rotZ(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
}  // namespace

void TamarOptions::validate() const {
  auto bad = [](const std::string& f, const std::string& why) {
    throw std::invalid_argument("TamarOptions." + f + " " + why);
  };
  camera.validate();
  front_end.validate();
  tracker.validate();
  if (!(water_mask_below_horizon_deg <= 45.0)) bad("water_mask_below_horizon_deg", "must be <= 45 (<= 0: off)");
  const std::pair<const char*, double> positive[] = {
      {"bearing_sigma_rad", bearing_sigma_rad},
      {"gps_velocity_sigma_mps", gps_velocity_sigma_mps},
      {"gps_position_sigma_m", gps_position_sigma_m},
      {"accel_sigma_mps2", accel_sigma_mps2},
      {"vertical_accel_sigma_mps2", vertical_accel_sigma_mps2},
      {"height_sigma_m", height_sigma_m},
      {"heading_sigma_rad", heading_sigma_rad},
      {"heading_random_walk_rad_rts", heading_random_walk_rad_rts},
      {"yaw_bias_sigma_radps", yaw_bias_sigma_radps},
      {"yaw_bias_random_walk_radps_rts", yaw_bias_random_walk_radps_rts},
      {"min_triangulation_baseline_m", min_triangulation_baseline_m},
      {"freeze_baseline_m", freeze_baseline_m},
      {"gate_sigma", gate_sigma}};
  for (const auto& [name, v] : positive)
    if (!(v > 0.0) || !std::isfinite(v)) bad(name, "must be finite and > 0");
  if (iterations < 1 || iterations > 10) bad("iterations", "must be in [1, 10]");
  if (min_rows < 1) bad("min_rows", "must be >= 1");
  if (tracker.max_track_frames < 2) bad("tracker.max_track_frames", "must be >= 2");
}

TamarOdometry::TamarOdometry(TamarOptions options)
    : options_((options.validate(), options)), front_(options_.front_end), tracker_(options_.camera, options_.tracker) {}

void TamarOdometry::addImu(const ImuSample& s) { front_.addImu(s); }

void TamarOdometry::addGps(const GpsFix& fix, const Eigen::Vector3d& p) {
  const GpsUpdate u = front_.addGps(fix, p);
  if (u.heading_aligned) {  // orientations stored before the alignment are in the old world
    views_.clear();
    depth_.clear();
    tracker_.reset();
    prev_R_gyro_.reset();
  }
  if (u.valid) pending_gps_velocity_ = front_.gpsVelocityWorld();
}

PoseEstimate TamarOdometry::emit(TimeNs t, const Eigen::Matrix3d& R, const Eigen::Vector3d& p, TrackingStatus st,
                                 const PoseQuality& q) {
  PoseEstimate e;
  e.t_ns = t;
  e.T_world_cam.linear() = R;
  e.T_world_cam.translation() = p;
  e.status = st;
  e.quality = q;
  e.quality.inliers = std::min(e.quality.inliers, e.quality.tracks);
  last_pose_ = e;
  return e;
}

void TamarOdometry::predict(double dt) {
  // Constant velocity, white acceleration (a boat's throttle, current and turns), heading
  // correction driven by the yaw-rate correction, which is itself a slow random walk.
  Mat8 F = Mat8::Identity();
  F.block<3, 3>(kP, kV) = Eigen::Matrix3d::Identity() * dt;
  F(kPsi, kBeta) = dt;
  x_ = F * x_;
  Mat8 Q = Mat8::Zero();
  for (int i = 0; i < 3; ++i) {
    const double s2 = std::pow(i < 2 ? options_.accel_sigma_mps2 : options_.vertical_accel_sigma_mps2, 2);
    Q(kP + i, kP + i) = s2 * dt * dt * dt / 3.0;
    Q(kP + i, kV + i) = Q(kV + i, kP + i) = s2 * dt * dt / 2.0;
    Q(kV + i, kV + i) = s2 * dt;
  }
  Q(kPsi, kPsi) = std::pow(options_.heading_random_walk_rad_rts, 2) * dt;
  Q(kBeta, kBeta) = options_.estimate_yaw_bias ? std::pow(options_.yaw_bias_random_walk_radps_rts, 2) * dt : 0.0;
  P_ = F * P_ * F.transpose() + Q;
  if (!options_.estimate_yaw_bias) {
    x_(kBeta) = 0.0;
    P_.row(kBeta).setZero();
    P_.col(kBeta).setZero();
    P_(kBeta, kBeta) = 1e-18;
  }
}

// The image rows at state x: eq. 11 (depth-free, direction) for every track whose home view is
// known, and the bearing along the epipolar line for tracks with a known inverse depth (scale).
void TamarOdometry::imageRows(const std::vector<Track>& tracks, const Eigen::Matrix3d& R_gyro, const Vec8& x,
                              std::vector<Row>& rows) const {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d p = x.segment<3>(kP);
  const Eigen::Matrix3d R_wc = rotZ(x(kPsi)) * R_gyro;
  const double sb = options_.bearing_sigma_rad;
  for (const auto& tr : tracks) {
    if (tr.age < 1) continue;
    const auto it = views_.find(tr.home_frame);
    if (it == views_.end()) continue;
    const View& h = it->second;
    const Eigen::Vector3d u = h.R_world_cam * tr.m_home, v = R_wc * tr.m_cur;
    const Eigen::Vector3d d = p - h.p_cam_in_world;
    const double dt_track = nsToSeconds(last_frame_t_ - h.t_ns);
    // Eq. 11 in the form of eq. 16: (s_t - s_h) . ((R_h m_h) x (R_t m_t)) = 0. Its rotation part
    // is the heading correction since the home view: (psi_t - psi_h) = beta * dt, approximately.
    if (d.norm() > 0.02) {
      // The true normal g is orthogonal to the baseline; its measured part along the baseline
      // is bearing noise only, which would pull s_t back towards s_h (errors-in-variables
      // shrinkage of the scale, docs/estimator.md). It is projected out: these rows measure the
      // direction of travel, not its length.
      const Eigen::Vector3d dh = d.normalized();
      Eigen::Vector3d g = u.cross(v);
      g -= g.dot(dh) * dh;
      const double s = std::sqrt(2.0) * sb * u.norm() * v.norm() * d.norm();
      Row r;
      r.r = g.dot(d) / s;
      r.J.setZero();
      r.J.segment<3>(kP) = g.transpose() / s;
      const double dpsi = u.cross(z.cross(v)).dot(d) / s;
      r.J(kPsi) = dpsi;
      (void)dt_track;
      rows.push_back(r);
    }
    const auto dit = depth_.find(tr.id);
    if (dit == depth_.end() || dit->second.baseline_m <= 0.0) continue;
    const Depth& dep = dit->second;
    // Bearing along the epipolar line against the direction to X = s_h + u / rho:
    // w = u + rho (s_h - s_t) is parallel to v when the step has the right length.
    const Eigen::Vector3d vh = v.normalized();
    Eigen::Vector3d e1 = d - d.dot(vh) * vh;
    if (e1.norm() < 1e-3) e1 = z.cross(vh);
    if (e1.norm() < 1e-6) continue;
    e1.normalize();
    // A noisy rho in the Jacobian attenuates the step it measures by rho^2 / (rho^2 + sigma^2)
    // (regression dilution): only well-known depths give scale rows. Features whose parallax
    // over the baseline cannot matter (rho + 2 sigma small) are a compass: rotation only.
    // A track cannot show that its parallax is below its own noise: "at infinity" is a
    // hypothesis, taken for frozen depths within 2 sigma of rho = 0 (skyline, far hills). A
    // scene whose far features stand at 1-3 km (rho ~ sigma) pollutes the compass with their
    // parallax; docs/estimator.md.
    const bool frozen = dep.baseline_m >= options_.freeze_baseline_m;
    const bool compass_row = frozen && std::abs(dep.rho) < 2.0 * dep.sigma;
    const bool scale_row = frozen && !compass_row && dep.rho > 0.0;
    if (!scale_row && !compass_row) continue;
    const double rho = scale_row ? dep.rho : 0.0;
    const Eigen::Vector3d w = u + rho * (h.p_cam_in_world - p);
    const double wn = w.norm();
    if (!(wn > 1e-9)) continue;
    const Eigen::Vector3d wh = w / wn;
    const Eigen::Matrix3d Pw = (Eigen::Matrix3d::Identity() - wh * wh.transpose()) / wn;
    const double depth_part = scale_row ? dep.sigma * std::abs(e1.dot(Pw * (h.p_cam_in_world - p))) : 0.0;
    const double s = std::sqrt(2.0 * sb * sb + depth_part * depth_part);
    Row r;
    r.r = e1.dot(wh - vh) / s;
    r.J.setZero();
    r.J.segment<3>(kP) = (-rho * e1.transpose() * Pw) / s;
    r.J(kPsi) = -e1.dot(z.cross(vh)) / s;
    // E[rho_hat^2] = rho^2 + sigma^2: the normal matrix is compensated so that the step is not
    // shrunk (the same errors-in-variables correction as solvePosition's, for the depth).
    if (scale_row) r.h_factor = std::max(0.0, 1.0 - std::pow(dep.sigma / dep.rho, 2));
    rows.push_back(r);
  }
}

// Rows that are not images: the GPS (velocity and a weak position) while anchored, the height of
// a floating camera during an outage.
void TamarOdometry::priorRows(const Vec8& x, std::vector<Row>& rows, bool anchored,
                              const std::optional<Eigen::Vector3d>& gps_p) const {
  auto add = [&](int idx, double value, double target, double sigma) {
    Row r;
    r.image = false;
    r.J.setZero();
    r.J(idx) = 1.0 / sigma;
    r.r = (value - target) / sigma;
    rows.push_back(r);
  };
  if (anchored && gps_p) {
    for (int i = 0; i < 3; ++i) add(kP + i, x(kP + i), (*gps_p)(i), options_.gps_position_sigma_m);
    if (pending_gps_velocity_) {
      for (int i = 0; i < 2; ++i) add(kV + i, x(kV + i), (*pending_gps_velocity_)(i), options_.gps_velocity_sigma_mps);
    }
  } else {
    add(kP + 2, x(kP + 2), z_anchor_m_, options_.height_sigma_m);
  }
}

// Gauss-Newton on the prediction plus the rows (an iterated Kalman update in information form);
// image rows are gated once, at the prediction, by their innovation.
int TamarOdometry::update(const std::vector<Track>& tracks, const Eigen::Matrix3d& R_gyro, bool anchored,
                          const std::optional<Eigen::Vector3d>& gps_p) {
  const Vec8 x_pred = x_;
  const Mat8 P_pred = P_;
  const Mat8 P_inv = P_pred.ldlt().solve(Mat8::Identity());
  std::vector<Row> rows;
  imageRows(tracks, R_gyro, x_pred, rows);
  std::vector<char> keep(rows.size(), 0);
  int accepted = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double S = 1.0 + (rows[i].J * P_pred * rows[i].J.transpose())(0, 0);
    keep[i] = rows[i].r * rows[i].r <= options_.gate_sigma * options_.gate_sigma * S ? 1 : 0;
    accepted += keep[i];
  }
  stats_.rows_accepted += static_cast<std::size_t>(accepted);
  stats_.rows_rejected += rows.size() - static_cast<std::size_t>(accepted);
  Vec8 x = x_pred;
  Mat8 H = P_inv, info_images = Mat8::Zero();
  for (int it = 0; it < options_.iterations; ++it) {
    std::vector<Row> img, pri;
    imageRows(tracks, R_gyro, x, img);
    priorRows(x, pri, anchored, gps_p);
    H = P_inv;
    info_images.setZero();
    Vec8 b = -P_inv * (x - x_pred);
    const std::size_t n = std::min(img.size(), keep.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (!keep[i]) continue;
      info_images += img[i].h_factor * img[i].J.transpose() * img[i].J;
      b -= img[i].J.transpose() * img[i].r;
    }
    H += info_images;
    for (const auto& r : pri) {
      H += r.J.transpose() * r.J;
      b -= r.J.transpose() * r.r;
    }
    const Vec8 dx = H.ldlt().solve(b);
    if (!dx.allFinite()) break;
    x += dx;
  }
  x_ = x;
  P_ = H.ldlt().solve(Mat8::Identity());
  P_ = 0.5 * (P_ + P_.transpose());
  pending_gps_velocity_.reset();
  // The information budget, against the prediction and the non-image rows.
  Mat8 info_prior = H - info_images;
  measureBudget(info_images, info_prior, !anchored);
  return accepted;
}

void TamarOdometry::measureBudget(const Mat8& img, const Mat8& prior, bool outage) {
  Eigen::Vector3d along(x_(kV), x_(kV + 1), 0.0);
  if (along.norm() < 1e-3) return;
  along.normalize();
  const Eigen::Vector3d cross = Eigen::Vector3d::UnitZ().cross(along);
  auto share = [&](const Eigen::Vector3d& a) {
    const double i = a.dot(img.block<3, 3>(kP, kP) * a), p = a.dot(prior.block<3, 3>(kP, kP) * a);
    return i + p > 0.0 ? i / (i + p) : 0.0;
  };
  const double sa = share(along), sc = share(cross);
  const double ih = img(kPsi, kPsi), ph = prior(kPsi, kPsi);
  const double sh = ih + ph > 0.0 ? ih / (ih + ph) : 0.0;
  auto acc = [&](InformationBudget& b) {
    const double n = static_cast<double>(b.frames);
    b.along_track = (b.along_track * n + sa) / (n + 1.0);
    b.cross_track = (b.cross_track * n + sc) / (n + 1.0);
    b.heading = (b.heading * n + sh) / (n + 1.0);
    ++b.frames;
  };
  acc(stats_.all);
  if (outage) acc(stats_.outage);
}

// Inverse depths along the home rays from the filter's positions: rho = e1.u / |d_perp| with e1
// the direction of the baseline across the current ray (exact when the rays are coplanar; at
// infinity rho -> 0 with a finite sigma). The longest baseline across the ray wins.
void TamarOdometry::triangulate(const std::vector<Track>& tracks, const View& cur) {
  std::unordered_map<std::uint64_t, Depth> next;
  next.reserve(tracks.size());
  for (const auto& tr : tracks) {
    Depth dep;
    if (const auto old = depth_.find(tr.id); old != depth_.end()) dep = old->second;
    const auto it = views_.find(tr.home_frame);
    if (tr.age >= 1 && it != views_.end()) {
      const View& h = it->second;
      const Eigen::Vector3d u = h.R_world_cam * tr.m_home, vh = (cur.R_world_cam * tr.m_cur).normalized();
      const Eigen::Vector3d d = cur.p_cam_in_world - h.p_cam_in_world;
      const Eigen::Vector3d dp = d - d.dot(vh) * vh;
      const double b = dp.norm();
      // Frozen once known well: later views of the track then measure the steps against it
      // (re-triangulating from the filter's own positions would only feed its scale back).
      // The choice depends on the baseline only: choosing by rho / sigma would keep the depths
      // whose noise made them look near, and shrink every step measured against them.
      const bool frozen = dep.baseline_m >= options_.freeze_baseline_m;
      if (!frozen && b >= options_.min_triangulation_baseline_m && b > dep.baseline_m) {
        dep.rho = dp.dot(u) / (b * b);
        dep.sigma = std::sqrt(2.0) * options_.bearing_sigma_rad * u.norm() / b;
        dep.baseline_m = b;
      }
    }
    next.emplace(tr.id, dep);
  }
  depth_.swap(next);
}

PoseEstimate TamarOdometry::addFrame(const CameraFrame& frame) {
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
    prev_R_gyro_.reset();
    return emit(t, R_opt ? *R_opt : R_last, p_last, TrackingStatus::kInitialising, q);
  }
  const Eigen::Matrix3d R_gyro = *R_opt;
  std::optional<Eigen::Matrix3d> R_cur_prev;
  if (prev_R_gyro_) R_cur_prev = R_gyro.transpose() * *prev_R_gyro_;
  prev_R_gyro_ = R_gyro;
  cv::Mat mask;
  if (options_.water_mask_below_horizon_deg > 0.0)
    mask = belowHorizonMask(options_.camera, rotZ(x_(kPsi)) * R_gyro, options_.water_mask_below_horizon_deg);
  const auto& tracks = tracker_.track(grey, R_cur_prev, mask);
  q.tracks = static_cast<int>(tracks.size());

  const std::optional<Eigen::Vector3d> gps_p = front_.anchor(t);
  if (!filter_started_) {
    if (!gps_p) return emit(t, R_gyro, p_last, TrackingStatus::kInitialising, q);
    x_.setZero();
    x_.segment<3>(kP) = *gps_p;
    x_.segment<3>(kV) = front_.gpsVelocityWorld();
    P_.setZero();
    P_.diagonal() << 0.25, 0.25, 0.25, 0.09, 0.09, 0.01, std::pow(options_.heading_sigma_rad, 2),
        options_.estimate_yaw_bias ? std::pow(options_.yaw_bias_sigma_radps, 2) : 1e-18;
    pending_gps_velocity_.reset();
    filter_started_ = true;
  } else {
    predict(nsToSeconds(t - last_filter_t_));
  }
  last_filter_t_ = t;
  const bool anchored = gps_p.has_value();
  if (anchored) z_anchor_m_ = gps_p->z();
  const int accepted = update(tracks, R_gyro, anchored, gps_p);
  q.inliers = accepted;

  View cur;
  cur.t_ns = t;
  cur.R_world_cam = rotZ(x_(kPsi)) * R_gyro;
  cur.p_cam_in_world = x_.segment<3>(kP);
  triangulate(tracks, cur);
  views_[tracker_.frameIndex()] = cur;
  while (!views_.empty() && views_.begin()->first <= tracker_.frameIndex() - options_.tracker.max_track_frames)
    views_.erase(views_.begin());

  if (anchored) {
    if (had_outage_frames_) {
      ++stats_.reanchors;
      stats_.last_reanchor_jump_m = (*gps_p - (cur.p_cam_in_world + offset_world_)).norm();
      had_outage_frames_ = false;
    }
    offset_world_ = *gps_p - cur.p_cam_in_world;
    return emit(t, cur.R_world_cam, *gps_p, TrackingStatus::kGpsAnchored, q);
  }
  had_outage_frames_ = true;
  TrackingStatus st = TrackingStatus::kTracking;
  if (accepted < options_.min_rows) {
    st = TrackingStatus::kDegraded;
    ++stats_.degraded_frames;
  }
  return emit(t, cur.R_world_cam, cur.p_cam_in_world + offset_world_, st, q);
}

std::map<std::string, double> TamarOdometry::diagnostics() const {
  return {{"info_images_along_track_outage", stats_.outage.along_track},
          {"info_images_cross_track_outage", stats_.outage.cross_track},
          {"info_images_heading_outage", stats_.outage.heading},
          {"info_outage_frames", static_cast<double>(stats_.outage.frames)},
          {"info_images_along_track_all", stats_.all.along_track},
          {"info_images_cross_track_all", stats_.all.cross_track},
          {"info_images_heading_all", stats_.all.heading},
          {"yaw_bias_radps", yawBiasRadps()},
          {"heading_correction_rad", headingCorrectionRad()},
          {"rows_accepted", static_cast<double>(stats_.rows_accepted)},
          {"rows_rejected", static_cast<double>(stats_.rows_rejected)},
          {"degraded_frames", static_cast<double>(stats_.degraded_frames)}};
}

}  // namespace tamar
