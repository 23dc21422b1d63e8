#include "estimator_config.hpp"

#include <stdexcept>

#include "tamar/config/reader.hpp"

namespace tamar::tools {
namespace {

using config::Reader;

void applyTracker(Reader& parent, const char* key, TrackerOptions& o) {
  Reader s(parent, key);
  s.get("max_features", o.max_features);
  s.get("max_track_frames", o.max_track_frames);
  s.get("grid_cols", o.grid_cols);
  s.get("grid_rows", o.grid_rows);
  s.get("min_distance_px", o.min_distance_px);
  s.get("quality_level", o.quality_level);
  s.get("block_size", o.block_size);
  s.get("klt_window_px", o.klt_window_px);
  s.get("klt_pyramid_levels", o.klt_pyramid_levels);
  s.get("klt_max_iterations", o.klt_max_iterations);
  s.get("klt_epsilon", o.klt_epsilon);
  s.get("fb_max_error_px", o.fb_max_error_px);
  s.get("klt_reference_frames", o.klt_reference_frames);
  s.get("reference_replaces_fb", o.reference_replaces_fb);
  s.get("klt_reference_levels", o.klt_reference_levels);
  s.get("klt_reference_views", o.klt_reference_views);
  s.get("border_px", o.border_px);
  s.get("use_gyro_prediction", o.use_gyro_prediction);
  s.get("detect_half_resolution", o.detect_half_resolution);
  s.finish();
  s.validated(s.prefix(), [&] { o.validate(); });
}

void applyMlesac(Reader& parent, const char* key, MlesacOptions& o) {
  Reader s(parent, key);
  s.get("cutoff_deg", o.cutoff_deg);
  s.get("inlier_sigma_deg", o.inlier_sigma_deg);
  s.get("min_iterations", o.min_iterations);
  s.get("max_iterations", o.max_iterations);
  s.get("confidence", o.confidence);
  s.get("em_iterations", o.em_iterations);
  s.get("min_sample_parallax_deg", o.min_sample_parallax_deg);
  s.get("seed", o.seed);
  s.finish();
  s.validated(s.prefix(), [&] { o.validate(); });
}

void applyRefiner(Reader& parent, const char* key, RefinerOptions& o) {
  Reader s(parent, key);
  s.get("max_iterations", o.max_iterations);
  s.get("sigma_bearing_rad", o.sigma_bearing_rad);
  s.get("rotation_prior_sigma_rad", o.rotation_prior_sigma_rad);
  s.get("step_tolerance", o.step_tolerance);
  s.finish();
  s.validated(s.prefix(), [&] { o.validate(); });
}

void applyPaper(Reader& parent, const char* key, VoOptions& o) {
  Reader s(parent, key);
  s.get("water_mask_below_horizon_deg", o.water_mask_below_horizon_deg);
  s.get("min_heading_speed_mps", o.min_heading_speed_mps);
  s.get("gps_timeout_s", o.gps_timeout_s);
  s.get("velocity_smoothing_fixes", o.velocity_smoothing_fixes);
  s.get("gps_smoothing_fixes", o.gps_smoothing_fixes);
  s.get("gps_smoothing_window_s", o.gps_smoothing_window_s);
  s.get("min_parallax_deg", o.min_parallax_deg);
  s.get("min_inliers", o.min_inliers);
  s.get("min_tracks", o.min_tracks);
  s.get("bearing_sigma_rad", o.bearing_sigma_rad);
  s.get("motion_prior_sigma_m", o.motion_prior_sigma_m);
  s.get("along_track_sigma_m", o.along_track_sigma_m);
  s.get("height_sigma_m", o.height_sigma_m);
  s.get("refine", o.refine);
  s.get("refine_window", o.refine_window);
  s.get("estimate_gyro_bias", o.estimate_gyro_bias);
  s.get("static_window_s", o.static_window_s);
  s.get("static_gyro_std_radps", o.static_gyro_std_radps);
  s.get("static_accel_std_mps2", o.static_accel_std_mps2);
  s.get("gravity_time_constant_s", o.gravity_time_constant_s);
  s.get("gravity_max_deviation_mps2", o.gravity_max_deviation_mps2);
  applyTracker(s, "tracker", o.tracker);
  applyMlesac(s, "mlesac", o.mlesac);
  applyRefiner(s, "refiner", o.refiner);
  s.finish();
  s.validated(s.prefix(), [&] { o.validate(); });
}

void applyKeyframeVo(Reader& parent, const char* key, peers::KeyframeVoOptions& o) {
  Reader s(parent, key);
  s.get("keyframe_parallax_deg", o.keyframe_parallax_deg);
  s.get("keyframe_max_frames", o.keyframe_max_frames);
  s.get("keyframe_min_map_inliers", o.keyframe_min_map_inliers);
  s.get("keyframe_weak_parallax_deg", o.keyframe_weak_parallax_deg);
  s.get("window_keyframes", o.window_keyframes);
  s.get("covisible_keyframes", o.covisible_keyframes);
  s.get("far_points", o.far_points);
  s.get("init_max_frames", o.init_max_frames);
  s.get("min_init_points", o.min_init_points);
  s.get("lost_after_frames", o.lost_after_frames);
  s.get("max_reprojection_px", o.max_reprojection_px);
  {
    Reader e(s, "essential");
    e.get("threshold_px", o.essential.threshold_px);
    e.get("confidence", o.essential.confidence);
    e.get("max_iterations", o.essential.max_iterations);
    e.get("min_inliers", o.essential.min_inliers);
    e.get("distance_thresh_baselines", o.essential.distance_thresh_baselines);
    e.finish();
  }
  {
    Reader e(s, "translation");
    e.get("threshold_px", o.translation.threshold_px);
    e.get("probability", o.translation.probability);
    e.get("max_iterations", o.translation.max_iterations);
    e.get("min_inliers", o.translation.min_inliers);
    e.finish();
  }
  {
    Reader e(s, "absolute");
    e.get("threshold_px", o.absolute.threshold_px);
    e.get("max_iterations", o.absolute.max_iterations);
    e.get("confidence", o.absolute.confidence);
    e.get("min_inliers", o.absolute.min_inliers);
    e.finish();
  }
  {
    Reader e(s, "triangulation");
    e.get("min_parallax_deg", o.triangulation.min_parallax_deg);
    e.get("max_reprojection_px", o.triangulation.max_reprojection_px);
    e.finish();
  }
  {
    Reader e(s, "bundle_adjustment");
    e.get("max_iterations", o.bundle_adjustment.max_iterations);
    e.get("huber_px", o.bundle_adjustment.huber_px);
    e.get("fixed_keyframes", o.bundle_adjustment.fixed_keyframes);
    e.finish();
  }
  s.finish();
}

void applyPeers(Reader& parent, const char* key, peers::PeerOptions& o) {
  Reader s(parent, key);
  s.get("registration_window_s", o.registration_window_s);
  s.get("registration_time_constant_s", o.registration_time_constant_s);
  s.get("registration_min_keyframes", o.registration_min_keyframes);
  s.get("register_to_velocity", o.register_to_velocity);
  s.get("registration_min_extent_m", o.registration_min_extent_m);
  s.get("registration_max_attitude_error_deg", o.registration_max_attitude_error_deg);
  s.getAs("scale", o.scale, [](const std::string& v) { return peers::peerScaleFromString(v); });
  applyTracker(s, "tracker", o.tracker);
  applyKeyframeVo(s, "vo", o.vo);
  s.finish();
  s.validated(s.prefix(), [&] { o.validate(); });
}

void applyTamar(Reader& parent, const char* key, ours::TamarOptions& o) {
  Reader s(parent, key);
  // tamar's additions to the peers' pipeline (off for the peers, so not under `vo`).
  s.get("position_prior_sigma_m", o.vo.position_prior_sigma_m);
  s.get("accel_sigma_mps2", o.vo.bundle_adjustment.accel_sigma_mps2);
  s.get("crab_rate_sigma_rad_per_sqrt_s", o.vo.bundle_adjustment.crab_rate_sigma_rad_per_sqrt_s);
  s.get("gyro_noise_rad_per_sqrt_s", o.vo.bundle_adjustment.gyro_noise_rad_per_sqrt_s);
  s.get("gyro_bias_sigma_radps", o.vo.bundle_adjustment.gyro_bias_sigma_radps);
  s.get("registration_window_s", o.registration_window_s);
  applyTracker(s, "tracker", o.tracker);
  applyKeyframeVo(s, "vo", o.vo);
  s.finish();
  s.validated(s.prefix(), [&] { o.validate(); });
}

}  // namespace

void sharePaperFrontEnd(EstimatorConfig& c) {
  c.peers.front_end = c.paper.frontEnd();
  c.peers.water_mask_below_horizon_deg = c.paper.water_mask_below_horizon_deg;
  c.tamar.front_end = c.paper.frontEnd();
  c.tamar.water_mask_below_horizon_deg = c.paper.water_mask_below_horizon_deg;
  c.deadreckoning.front_end = c.paper.frontEnd();
  c.deadreckoning.hold_height = c.paper.height_sigma_m > 0.0;
}

EstimatorConfig loadEstimatorConfig(const YAML::Node& node, const std::string& where, EstimatorConfig c) {
  Reader top(node, "estimator", where);
  applyPaper(top, "paper", c.paper);
  applyPeers(top, "peers", c.peers);
  applyTamar(top, "tamar", c.tamar);
  top.finish();
  return c;
}

EstimatorConfig estimatorConfigFor(const sim::Scenario& scenario, const sim::Simulator& simulator) {
  return withCalibration(loadEstimatorConfig(scenario.estimator, scenario.source), simulator.intrinsics(),
                         simulator.T_body_cam(), simulator.T_body_imu());
}

EstimatorConfig withCalibration(EstimatorConfig c, const PinholeRadtan& camera, const Eigen::Isometry3d& T_body_cam,
                                const Eigen::Isometry3d& T_body_imu) {
  const Eigen::Matrix3d R_cam_imu = T_body_cam.linear().transpose() * T_body_imu.linear();
  c.paper.camera = camera;
  c.paper.orientation.R_cam_imu = R_cam_imu;
  c.paper.R_body_imu = T_body_imu.linear();
  c.peers.camera = camera;
  c.peers.vo.setFocal(c.peers.camera.fx_px);
  c.tamar.camera = camera;
  c.tamar.vo.setFocal(c.tamar.camera.fx_px);
  sharePaperFrontEnd(c);
  c.paper.validate();
  c.peers.validate();
  c.tamar.validate();
  c.deadreckoning.validate();
  return c;
}

}  // namespace tamar::tools
