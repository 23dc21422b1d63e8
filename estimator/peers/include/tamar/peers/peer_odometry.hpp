// The peer estimators behind the same Odometry interface as ours, fed the very same streams:
//   "essential5pt": OpenCV findEssentialMat + recoverPose per frame pair (rotation and direction
//                   from vision alone), scale from the GPS speed over ground — the classic
//                   monocular baseline;
//   "opengv2pt":    the gyro rotation with OpenGV's TranslationOnlySacProblem RANSAC (as
//                   Kimera-VIO's mono front end), scale from the speed over ground.
// Both use our FeatureTracker (same tracks as ours: fair) and our OrientationIntegrator, and the
// same GPS policy as ours: anchored to the fix while it is valid, dead reckoning by vision after.
// Frame-to-frame only: no multi-view scale, no refinement — that is what makes them baselines.
#pragma once

#include <Eigen/Geometry>
#include <deque>
#include <optional>
#include <unordered_map>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/estimator/feature_tracker.hpp"
#include "tamar/estimator/gps_anchor.hpp"
#include "tamar/estimator/odometry.hpp"
#include "tamar/estimator/orientation_integrator.hpp"
#include "tamar/peers/relative_motion.hpp"

namespace tamar::peers {

enum class PeerMethod { kEssential5pt, kOpengv2pt };

struct PeerOptions {
  PinholeRadtan camera = flea3Default();
  OrientationOptions orientation;   ///< holds R_cam_imu
  TrackerOptions tracker;
  EssentialOptions essential;
  TranslationOnlyOptions translation;
  Eigen::Matrix3d R_body_imu = Eigen::Matrix3d::Identity();
  double min_heading_speed_mps = 0.5;  ///< slower fixes do not give a course
  double gps_timeout_s = 1.5;          ///< a valid fix older than this no longer anchors
  double water_mask_below_horizon_deg = 1.5;  ///< as VoOptions: the same tracks as ours
  void validate() const;               ///< throws std::invalid_argument naming the field
};

class PeerOdometry : public Odometry {
 public:
  PeerOdometry(PeerMethod method, PeerOptions options = {});

  std::string name() const override;
  void addImu(const ImuSample& sample) override;
  void addGps(const GpsFix& fix, const Eigen::Vector3d& p_gps_in_world_m) override;
  PoseEstimate addFrame(const CameraFrame& frame) override;

  std::size_t failedSolves() const { return failed_solves_; }

 private:
  std::optional<Eigen::Vector3d> gpsPositionAt(TimeNs t) const;

  PeerMethod method_;
  PeerOptions options_;
  OrientationIntegrator integrator_;
  FeatureTracker tracker_;
  bool attitude_set_ = false;
  bool heading_aligned_ = false;
  std::deque<AnchorFix> fixes_;
  bool gps_valid_ = false;
  double last_sog_mps_ = 0.0;
  std::unordered_map<std::uint64_t, Eigen::Vector3d> prev_m_;  ///< track id -> m in the previous frame
  std::optional<Eigen::Matrix3d> prev_R_world_cam_gyro_;
  std::optional<Eigen::Isometry3d> prev_T_world_cam_;
  Eigen::Vector3d last_velocity_mps_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gps_velocity_world_ = Eigen::Vector3d::Zero();  ///< from the last fix's SOG and COG
  TimeNs prev_t_ns_ = -1;
  std::size_t failed_solves_ = 0;
};

}  // namespace tamar::peers
