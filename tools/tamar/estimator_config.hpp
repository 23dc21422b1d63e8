// The scenario's `estimator:` section: options of each estimator `tamar run` and
// `tamar montecarlo` drive, read from YAML here (the options structs know nothing of YAML).
//
//   estimator:
//     paper:                       # VoOptions (docs/estimator.md)
//       motion_prior_sigma_m: 0.5
//       tracker: {max_features: 300}
//       mlesac: {cutoff_deg: 5}
//       refiner: {rotation_prior_sigma_rad: 3e-3}
//     peers:                       # PeerOptions shared by essential5pt and opengv2pt (docs/peers.md)
//       scale: map                 # or sog
//       tracker: {max_features: 300}
//       vo: {keyframe_parallax_deg: 1.5, window_keyframes: 12, bundle_adjustment: {huber_px: 1.5}}
//     tamar:                       # TamarOptions (docs/tamar.md)
//       tracker: {max_features: 300}
//       position_prior_sigma_m: 0.5  # the GPS track's prior on keyframes (tamar only)
//       accel_sigma_mps2: 0          # the boat's dynamics in the bundle adjustment (tamar only; 0 = off)
//       gyro_noise_rad_per_sqrt_s: 0 # the gyro-bias state (tamar only; 0 = off)
//       vo: {window_keyframes: 12}   # every peers.vo key
//     (the peers and tamar take the paper's front end and water mask: exactly as informed as ours)
//
// Every key is checked: an unknown key or a wrong type is an error naming the file, the dotted
// key and the known keys. `--set estimator.paper.motion_prior_sigma_m=0.2` overrides any of them.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

#include "tamar/estimator/dead_reckoning.hpp"
#include "tamar/estimator/visual_odometry.hpp"
#include "tamar/ours/tamar_odometry.hpp"
#include "tamar/peers/peer_odometry.hpp"
#include "tamar/sim/scenario.hpp"
#include "tamar/sim/simulator.hpp"

namespace tamar::tools {

struct EstimatorConfig {
  VoOptions paper;           ///< camera, R_cam_imu and R_body_imu are set by the wiring, not YAML
  peers::PeerOptions peers;  ///< idem
  ours::TamarOptions tamar;  ///< idem (docs/tamar.md)
  /// The dead-reckoning baseline: its front end takes the `paper` section's front-end settings
  /// (smoothing, timeouts, gyro bias), so that it is exactly the paper's motion prior alone.
  DeadReckoningOptions deadreckoning;
};

/// Applies `node` (the scenario's `estimator:` section; null or {} = defaults) onto `base`.
/// `where` names the file for messages. Throws std::invalid_argument.
EstimatorConfig loadEstimatorConfig(const YAML::Node& node, const std::string& where, EstimatorConfig base = {});

/// What `tamar run` gives the estimators for a scenario: its `estimator:` section over the
/// defaults, then the simulated camera's intrinsics and mounting (R_cam_imu, R_body_imu).
EstimatorConfig estimatorConfigFor(const sim::Scenario& scenario, const sim::Simulator& simulator);

/// The peers and the baseline take the paper's front end (VoOptions::frontEnd) and water mask,
/// and the baseline its height hold: exactly as informed as ours.
void sharePaperFrontEnd(EstimatorConfig& config);

/// `config` with a camera's intrinsics and mounting (T_body_cam, T_body_imu) set for every
/// estimator, validated: what estimatorConfigFor does with the simulator's, and replay with a
/// dataset's sensor.yaml.
EstimatorConfig withCalibration(EstimatorConfig config, const PinholeRadtan& camera, const Eigen::Isometry3d& T_body_cam,
                                const Eigen::Isometry3d& T_body_imu);

}  // namespace tamar::tools
