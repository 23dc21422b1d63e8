#include "estimator_config.hpp"

#include <functional>
#include <map>
#include <stdexcept>

#include "tamar/sim/key_suggestion.hpp"

namespace tamar::tools {
namespace {

/// A strict key -> setter table for one YAML mapping (yaml-cpp has no schema support).
class Section {
 public:
  Section(std::string where, std::string path) : where_(std::move(where)), path_(std::move(path)) {}

  void num(const char* key, double& field) {
    setters_[key] = [&field](const YAML::Node& v) { field = v.as<double>(); };
  }
  void integer(const char* key, int& field) {
    setters_[key] = [&field](const YAML::Node& v) { field = v.as<int>(); };
  }
  void flag(const char* key, bool& field) {
    setters_[key] = [&field](const YAML::Node& v) { field = v.as<bool>(); };
  }
  void u64(const char* key, std::uint64_t& field) {
    setters_[key] = [&field](const YAML::Node& v) { field = v.as<std::uint64_t>(); };
  }
  void sub(const char* key, std::function<void(const YAML::Node&, const std::string&)> apply) {
    const std::string path = path_ + "." + key;
    setters_[key] = [apply, path](const YAML::Node& v) { apply(v, path); };
  }

  void apply(const YAML::Node& node) const {
    if (!node || node.IsNull()) return;
    if (!node.IsMap()) throw std::invalid_argument(at(node) + path_ + ": must be a mapping of options");
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      const auto it = setters_.find(key);
      if (it == setters_.end()) {
        std::vector<std::string> known;
        for (const auto& s : setters_) known.push_back(s.first);
        throw std::invalid_argument(at(kv.first) + "unknown key '" + path_ + "." + key + "'" +
                                    sim::unknownKeyHint(key, known, path_));
      }
      try {
        it->second(kv.second);
      } catch (const YAML::Exception& e) {
        throw std::invalid_argument(at(kv.second) + "key '" + path_ + "." + key + "': wrong type (" + e.msg + ")");
      }
    }
  }

  std::string at(const YAML::Node& n) const {
    // Sections cloned out of the scenario lose their marks (line -1): then only the file is named.
    return n.Mark().line >= 0 ? where_ + ":" + std::to_string(n.Mark().line + 1) + ": " : where_ + ": ";
  }

 private:
  std::string where_, path_;
  std::map<std::string, std::function<void(const YAML::Node&)>> setters_;
};

void applyTracker(const YAML::Node& n, const std::string& where, const std::string& path, TrackerOptions& o) {
  Section s(where, path);
  s.integer("max_features", o.max_features);
  s.integer("max_track_frames", o.max_track_frames);
  s.integer("grid_cols", o.grid_cols);
  s.integer("grid_rows", o.grid_rows);
  s.num("min_distance_px", o.min_distance_px);
  s.num("quality_level", o.quality_level);
  s.integer("block_size", o.block_size);
  s.integer("klt_window_px", o.klt_window_px);
  s.integer("klt_pyramid_levels", o.klt_pyramid_levels);
  s.integer("klt_max_iterations", o.klt_max_iterations);
  s.num("klt_epsilon", o.klt_epsilon);
  s.num("fb_max_error_px", o.fb_max_error_px);
  s.num("border_px", o.border_px);
  s.flag("use_gyro_prediction", o.use_gyro_prediction);
  s.flag("detect_half_resolution", o.detect_half_resolution);
  s.apply(n);
}

void applyMlesac(const YAML::Node& n, const std::string& where, const std::string& path, MlesacOptions& o) {
  Section s(where, path);
  s.num("cutoff_deg", o.cutoff_deg);
  s.num("inlier_sigma_deg", o.inlier_sigma_deg);
  s.integer("min_iterations", o.min_iterations);
  s.integer("max_iterations", o.max_iterations);
  s.num("confidence", o.confidence);
  s.integer("em_iterations", o.em_iterations);
  s.num("min_sample_parallax_deg", o.min_sample_parallax_deg);
  s.u64("seed", o.seed);
  s.apply(n);
}

void applyRefiner(const YAML::Node& n, const std::string& where, const std::string& path, RefinerOptions& o) {
  Section s(where, path);
  s.integer("max_iterations", o.max_iterations);
  s.num("sigma_bearing_rad", o.sigma_bearing_rad);
  s.num("rotation_prior_sigma_rad", o.rotation_prior_sigma_rad);
  s.num("step_tolerance", o.step_tolerance);
  s.apply(n);
}

void applyPaper(const YAML::Node& n, const std::string& where, const std::string& path, VoOptions& o) {
  Section s(where, path);
  s.num("water_mask_below_horizon_deg", o.water_mask_below_horizon_deg);
  s.num("min_heading_speed_mps", o.min_heading_speed_mps);
  s.num("gps_timeout_s", o.gps_timeout_s);
  s.integer("velocity_smoothing_fixes", o.velocity_smoothing_fixes);
  s.integer("gps_smoothing_fixes", o.gps_smoothing_fixes);
  s.num("gps_smoothing_window_s", o.gps_smoothing_window_s);
  s.num("min_parallax_deg", o.min_parallax_deg);
  s.integer("min_inliers", o.min_inliers);
  s.integer("min_tracks", o.min_tracks);
  s.num("bearing_sigma_rad", o.bearing_sigma_rad);
  s.num("motion_prior_sigma_m", o.motion_prior_sigma_m);
  s.num("along_track_sigma_m", o.along_track_sigma_m);
  s.num("height_sigma_m", o.height_sigma_m);
  s.flag("refine", o.refine);
  s.integer("refine_window", o.refine_window);
  s.flag("estimate_gyro_bias", o.estimate_gyro_bias);
  s.num("static_window_s", o.static_window_s);
  s.num("static_gyro_std_radps", o.static_gyro_std_radps);
  s.num("static_accel_std_mps2", o.static_accel_std_mps2);
  s.sub("tracker", [&](const YAML::Node& v, const std::string& p) { applyTracker(v, where, p, o.tracker); });
  s.sub("mlesac", [&](const YAML::Node& v, const std::string& p) { applyMlesac(v, where, p, o.mlesac); });
  s.sub("refiner", [&](const YAML::Node& v, const std::string& p) { applyRefiner(v, where, p, o.refiner); });
  s.apply(n);
}

void applyKeyframeVo(const YAML::Node& n, const std::string& where, const std::string& path, peers::KeyframeVoOptions& o) {
  Section s(where, path);
  s.num("keyframe_parallax_deg", o.keyframe_parallax_deg);
  s.integer("keyframe_max_frames", o.keyframe_max_frames);
  s.integer("keyframe_min_map_inliers", o.keyframe_min_map_inliers);
  s.integer("window_keyframes", o.window_keyframes);
  s.integer("init_max_frames", o.init_max_frames);
  s.integer("min_init_points", o.min_init_points);
  s.integer("lost_after_frames", o.lost_after_frames);
  s.num("max_reprojection_px", o.max_reprojection_px);
  s.sub("essential", [&](const YAML::Node& v, const std::string& p) {
    Section e(where, p);
    e.num("threshold_px", o.essential.threshold_px);
    e.num("confidence", o.essential.confidence);
    e.integer("max_iterations", o.essential.max_iterations);
    e.integer("min_inliers", o.essential.min_inliers);
    e.num("distance_thresh_baselines", o.essential.distance_thresh_baselines);
    e.apply(v);
  });
  s.sub("translation", [&](const YAML::Node& v, const std::string& p) {
    Section e(where, p);
    e.num("threshold_px", o.translation.threshold_px);
    e.num("probability", o.translation.probability);
    e.integer("max_iterations", o.translation.max_iterations);
    e.integer("min_inliers", o.translation.min_inliers);
    e.apply(v);
  });
  s.sub("absolute", [&](const YAML::Node& v, const std::string& p) {
    Section e(where, p);
    e.num("threshold_px", o.absolute.threshold_px);
    e.integer("max_iterations", o.absolute.max_iterations);
    e.num("confidence", o.absolute.confidence);
    e.integer("min_inliers", o.absolute.min_inliers);
    e.apply(v);
  });
  s.sub("triangulation", [&](const YAML::Node& v, const std::string& p) {
    Section e(where, p);
    e.num("min_parallax_deg", o.triangulation.min_parallax_deg);
    e.num("max_reprojection_px", o.triangulation.max_reprojection_px);
    e.apply(v);
  });
  s.sub("bundle_adjustment", [&](const YAML::Node& v, const std::string& p) {
    Section e(where, p);
    e.integer("max_iterations", o.bundle_adjustment.max_iterations);
    e.num("huber_px", o.bundle_adjustment.huber_px);
    e.integer("fixed_keyframes", o.bundle_adjustment.fixed_keyframes);
    e.apply(v);
  });
  s.apply(n);
}

void applyPeers(const YAML::Node& n, const std::string& where, const std::string& path, peers::PeerOptions& o) {
  Section s(where, path);
  s.num("registration_window_s", o.registration_window_s);
  s.integer("registration_min_keyframes", o.registration_min_keyframes);
  s.flag("register_to_velocity", o.register_to_velocity);
  s.num("registration_min_extent_m", o.registration_min_extent_m);
  s.sub("scale", [&](const YAML::Node& v, const std::string& p) {
    try {
      o.scale = peers::peerScaleFromString(v.as<std::string>());
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + ": key '" + p + "': " + e.what());
    }
  });
  s.sub("tracker", [&](const YAML::Node& v, const std::string& p) { applyTracker(v, where, p, o.tracker); });
  s.sub("vo", [&](const YAML::Node& v, const std::string& p) { applyKeyframeVo(v, where, p, o.vo); });
  s.apply(n);
}

void applyTamar(const YAML::Node& n, const std::string& where, const std::string& path, ours::TamarOptions& o) {
  Section s(where, path);
  // tamar's additions to the peers' pipeline (off for the peers, so not under `vo`).
  s.num("position_prior_sigma_m", o.vo.position_prior_sigma_m);
  s.num("accel_sigma_mps2", o.vo.bundle_adjustment.accel_sigma_mps2);
  s.sub("tracker", [&](const YAML::Node& v, const std::string& p) { applyTracker(v, where, p, o.tracker); });
  s.sub("vo", [&](const YAML::Node& v, const std::string& p) { applyKeyframeVo(v, where, p, o.vo); });
  s.apply(n);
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
  Section top(where, "estimator");
  top.sub("paper", [&](const YAML::Node& v, const std::string& p) { applyPaper(v, where, p, c.paper); });
  top.sub("peers", [&](const YAML::Node& v, const std::string& p) { applyPeers(v, where, p, c.peers); });
  top.sub("tamar", [&](const YAML::Node& v, const std::string& p) { applyTamar(v, where, p, c.tamar); });
  top.apply(node);
  try {
    c.paper.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(where + ": estimator.paper: " + e.what());
  }
  try {
    c.peers.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(where + ": estimator.peers: " + e.what());
  }
  try {
    c.tamar.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(where + ": estimator.tamar: " + e.what());
  }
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
