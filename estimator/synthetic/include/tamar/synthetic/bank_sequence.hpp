// A renderer-free synthetic river passage in the scenarios' regime, as feature tracks: a boat
// heading east at `speed_mps` (0.15 m per frame at 20 fps), a side-looking camera to port (north),
// a bank of points 25-150 m away and distant hills, wave roll/pitch/yaw, an optional speed change.
// Tracks carry ids and undistorted normalised projections with pixel noise; they break at random
// (as KLT tracks do) and some drift (outliers). IMU (gyro + gravity) and GPS fixes (noisy
// positions, speed and course over ground, invalid during the outage) come from the same motion.
// World: ENU; body: x forward, y port, z up; the IMU is the body.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/estimator/feature_tracker.hpp"
#include "tamar/estimator/messages.hpp"

namespace tamar::synthetic {

struct BankSequenceOptions {
  double duration_s = 40.0;
  double frame_rate_hz = 20.0;
  double imu_rate_hz = 200.0;
  double gps_rate_hz = 5.0;
  double speed_mps = 3.0;                ///< 0.15 m per frame at 20 fps
  double speed_change_at_s = -1.0;       ///< < 0: none
  double speed_change_factor = 1.25;     ///< speed after the change over speed before
  /// At speed_change_at_s the track also turns by this (deg, + = to port, towards the bank) while
  /// the heading does not: a change of crab angle (a cross-stream set). 0: none.
  double crab_change_deg = 0.0;
  double outage_start_s = 20.0;          ///< GPS invalid from here on (> duration_s: never)
  double bank_min_m = 25.0, bank_max_m = 150.0;  ///< lateral distance of the bank points
  double bank_points_per_m = 2.5;        ///< along the track (about 250 visible)
  int hill_points = 60;                  ///< 2-5 km away
  double noise_px = 0.5;                 ///< Gaussian, each coordinate
  double track_break_per_frame = 0.01;   ///< probability a track ends and restarts with a new id
  double outlier_fraction = 0.02;        ///< tracks that drift 0.3 px per frame
  double gps_noise_m = 1.0;              ///< horizontal, per fix
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();  ///< added to every gyro sample (IMU axes)
  double camera_height_m = 2.0;
  double roll_amplitude_rad = 0.03, pitch_amplitude_rad = 0.015, yaw_amplitude_rad = 0.01;
  PinholeRadtan camera = flea3Default();
  std::uint64_t seed = 1;
  void validate() const;  ///< throws std::invalid_argument naming the field
};

struct BankSequence {
  std::vector<TimeNs> frame_t_ns;
  std::vector<std::vector<Track>> tracks;        ///< per frame
  std::vector<Eigen::Isometry3d> T_world_cam;    ///< true, per frame
  std::vector<ImuSample> imu;
  std::vector<GpsFix> gps;                       ///< lat/lon are nominal; use gps_p_in_world
  std::vector<Eigen::Vector3d> gps_p_in_world;   ///< noisy camera position at each fix
  Eigen::Matrix3d R_cam_imu = Eigen::Matrix3d::Identity();
  PinholeRadtan camera;
};

BankSequence makeBankSequence(const BankSequenceOptions& options);

}  // namespace tamar::synthetic
