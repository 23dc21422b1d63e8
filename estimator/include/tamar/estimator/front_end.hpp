// The estimator front end shared by every estimator (ours, the peers, dead reckoning): what they
// all need before, beside and apart from the images.
//
//  - attitude at the first IMU sample: roll and pitch from gravity (or a given R_world_imu);
//  - gyro orientation propagation (paper eq. 1, OrientationIntegrator) with the gyro bias
//    measured while the boat lies still (beyond the paper);
//  - roll and pitch held to gravity by an explicit complementary filter (Mahony et al. 2008):
//    without it a MEMS gyro's turn-on bias tilts the attitude by degrees a minute (beyond the
//    paper, which is silent on it; heading stays the gyro's);
//  - heading alignment: yaw from the GPS course over ground at the first moving fix, assuming the
//    body x axis points along the course;
//  - GPS anchoring (gps_anchor.hpp): the mean of the last fixes carried by the GPS velocity;
//  - speed over ground and crab angle (GPS course minus the camera's optical-axis heading), each
//    averaged over the last fixes;
//  - the dead-reckoned motion prior: the gyro heading of the camera plus the crab angle gives the
//    direction of travel, the speed over ground its length. This is the `paper` estimator's
//    constant-velocity prediction (visual_odometry.cpp), and the `deadreckoning` baseline alone.
//
// Frames and units: world is ENU (x east, y north, z up, m); R_world_cam maps camera coordinates
// into world; headings are radians from east, counter-clockwise; GPS course is degrees clockwise
// from north (as the receiver gives it). Feed messages in time order; out-of-order and invalid
// messages are counted, never used.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <deque>
#include <optional>

#include "tamar/estimator/gps_anchor.hpp"
#include "tamar/estimator/messages.hpp"
#include "tamar/estimator/orientation_integrator.hpp"

namespace tamar {

struct FrontEndOptions {
  OrientationOptions orientation;   ///< holds R_cam_imu

  /// Attitude of the IMU in world at the first sample. Unset: roll and pitch from gravity (the
  /// first accelerometer sample) and yaw from the GPS course over ground at the first moving fix,
  /// assuming the body x axis points along the course (`R_body_imu` maps imu into body).
  std::optional<Eigen::Matrix3d> R_world_imu_initial;
  Eigen::Matrix3d R_body_imu = Eigen::Matrix3d::Identity();
  double min_heading_speed_mps = 0.5;   ///< slower fixes give no course (no alignment, no crab)

  double gps_timeout_s = 1.5;           ///< a valid fix older than this no longer anchors
  /// Beyond the paper: the speed over ground and the crab angle are averaged over the last N
  /// fixes (one fix carries the sway and speed noise of that instant). 1 = the paper's last reading.
  int velocity_smoothing_fixes = 5;
  int gps_smoothing_fixes = 4;          ///< anchor = mean of the last N fixes carried by the GPS velocity
  double gps_smoothing_window_s = 4.5;  ///< fixes older than this (before the last) are not averaged

  bool estimate_gyro_bias = true;       ///< while static (beyond the paper)
  double static_window_s = 1.0;         ///< still for this long: the mean rate is the bias
  double static_gyro_std_radps = 0.004;
  double static_accel_std_mps2 = 0.05;

  /// Beyond the paper: roll and pitch held to gravity. The accelerometer's specific force, less the
  /// centripetal acceleration of a turn (gyro rate x the mean speed over ground along body x), is
  /// taken as up; a surge (leaving the quay, slowing down) leans it uncorrected. The gyro's
  /// attitude is turned towards up at 1 / this time constant, and an integral term learns the roll
  /// and pitch rate bias (critically damped: k_I = k_P^2 / 4). Long against the waves' periods
  /// (2-5 s), whose accelerations it averages out. The correction is perpendicular to the
  /// vertical: the heading is the gyro's. 0 = off (paper eq. 1 alone).
  double gravity_time_constant_s = 20.0;
  /// A sample whose specific force differs from g by more than this (a slam, a hard turn) is not
  /// used for the correction (counted in FrontEndStats::tilt_samples_rejected).
  double gravity_max_deviation_mps2 = 1.0;

  void validate() const;  ///< throws std::invalid_argument naming the field ("FrontEndOptions.x")
  bool operator==(const FrontEndOptions&) const = default;
};

/// Counters of what the front end refused or did (nothing is dropped silently).
struct FrontEndStats {
  std::size_t imu_out_of_order = 0;  ///< samples not newer than the last one: ignored
  std::size_t invalid_imu = 0;
  std::size_t gps_out_of_order = 0;  ///< fixes older than the last one: ignored
  std::size_t gps_invalid = 0;       ///< fixes marked invalid / unusable (the outage)
  std::size_t bias_updates = 0;      ///< gyro bias measured while still
  std::size_t tilt_samples_rejected = 0;  ///< IMU samples too far from 1 g to correct the tilt with
};

/// What one addGps did.
struct GpsUpdate {
  bool accepted = false;         ///< in order (an invalid fix is accepted: it starts the outage)
  bool valid = false;            ///< a usable fix: anchoring, speed and crab were updated
  bool heading_aligned = false;  ///< this fix aligned the heading: the world turned about z, so
                                 ///< orientations stored before it are stale
};

/// What the estimator knows of the step before the frame it is predicting.
struct MotionPriorInput {
  Eigen::Vector3d p_prev_cam_in_world = Eigen::Vector3d::Zero();  ///< camera position at the previous view (m)
  TimeNs t_prev_ns = 0;                 ///< time of that view
  bool prev_gps_anchored = false;       ///< that view was anchored to GPS
  TimeNs t_ns = 0;                      ///< time of the frame being predicted
  Eigen::Matrix3d R_world_cam = Eigen::Matrix3d::Identity();  ///< its gyro orientation
  bool hold_height = true;              ///< the predicted z is the height at the last anchored view
};

/// The dead-reckoned prediction of the camera position at a frame.
struct MotionPrior {
  Eigen::Vector3d p_pred_cam_in_world = Eigen::Vector3d::Zero();  ///< (m)
  /// Unit horizontal direction of travel (world); unset before any GPS course: then the
  /// prediction is the previous position (no motion is invented).
  std::optional<Eigen::Vector3d> v_dir_world;
  bool height_held = false;             ///< z was set to the last anchored height
};

class FrontEnd {
 public:
  explicit FrontEnd(FrontEndOptions options = {});

  /// One IMU sample in the right-handed imu frame; throws std::invalid_argument on a raw SiIMU02
  /// sample. Returns false when it was ignored (invalid or out of order, counted).
  bool addImu(const ImuSample& sample);
  /// One GPS fix with its position in world (m). An invalid fix ends anchoring (the outage).
  GpsUpdate addGps(const GpsFix& fix, const Eigen::Vector3d& p_gps_in_world_m);

  /// Attitude set (first IMU sample) and heading aligned (given, or from a moving fix).
  bool ready() const { return attitude_set_ && heading_aligned_; }
  bool headingAligned() const { return heading_aligned_; }
  /// Gyro orientation of the camera at t; nullopt before the first sample or too far past the last.
  std::optional<Eigen::Matrix3d> cameraOrientationAt(TimeNs t_ns) const { return integrator_.cameraOrientationAt(t_ns); }

  /// The GPS-anchored camera position at t (the last fixes carried by the GPS velocity), or
  /// nullopt when the last fix was invalid or is older than gps_timeout_s. A frame that is
  /// anchored here sets the height that the motion prior holds during the outage.
  std::optional<Eigen::Vector3d> anchor(TimeNs t_ns);
  /// The same without remembering the height.
  std::optional<Eigen::Vector3d> gpsPositionAt(TimeNs t_ns) const;
  bool gpsValid() const { return gps_valid_; }

  /// Mean speed over ground of the last fixes (m/s); 0 before any fix.
  double speedOverGroundMps() const { return sog_mps_mean_; }
  /// Mean crab angle (GPS course minus optical-axis heading, rad) of the last fixes; nullopt
  /// before a moving fix after alignment.
  std::optional<double> crabRad() const;
  /// Horizontal velocity of the last valid fix (world, m/s), zero when slower than min_heading_speed_mps.
  const Eigen::Vector3d& gpsVelocityWorld() const { return gps_velocity_world_; }

  /// The dead-reckoned motion prior at a frame: call once per frame, in time order (it keeps the
  /// course at the last anchored view for its fallback). Direction = the camera's gyro heading plus
  /// the mean crab angle of the last fixes; without a crab angle (or with a near-vertical optical
  /// axis) the GPS course at the last anchored view turned by the gyro yaw since then. Length =
  /// the mean speed over ground times the time since the previous view. The last direction
  /// found is kept while neither gives one.
  MotionPrior predict(const MotionPriorInput& in);

  const FrontEndStats& stats() const { return stats_; }
  const Eigen::Vector3d& gyroBias() const { return integrator_.gyroBias(); }
  /// The roll and pitch rate bias learned by the tilt correction (imu frame, rad/s), on top of gyroBias().
  const Eigen::Vector3d& tiltBias() const { return tilt_bias_radps_; }
  const OrientationIntegrator& integrator() const { return integrator_; }
  const FrontEndOptions& options() const { return options_; }

 private:
  void updateBias(const ImuSample& s);
  Eigen::Vector3d tiltCorrection(const ImuSample& s, double dt_s);
  bool alignHeading(const GpsFix& fix);

  FrontEndOptions options_;
  OrientationIntegrator integrator_;
  bool attitude_set_ = false;
  bool heading_aligned_ = false;
  std::deque<ImuSample> static_window_;
  Eigen::Vector3d tilt_bias_radps_ = Eigen::Vector3d::Zero();
  std::deque<AnchorFix> fixes_;      ///< the last gps_smoothing_fixes valid fixes
  bool gps_valid_ = false;
  TimeNs last_imu_t_ = -1;
  TimeNs last_gps_t_ = -1;
  std::deque<double> sog_mps_;       ///< speed over ground, last fixes
  double sog_mps_mean_ = 0.0;
  std::deque<double> crab_rad_;      ///< GPS course minus optical-axis heading, last fixes
  Eigen::Vector3d gps_velocity_world_ = Eigen::Vector3d::Zero();
  std::optional<Eigen::Vector3d> v_dir_world_;   ///< last direction of travel found
  std::optional<Eigen::Vector3d> v_dir_anchor_;  ///< GPS course at the last anchored view
  Eigen::Matrix3d R_world_cam_at_anchor_ = Eigen::Matrix3d::Identity();
  std::optional<double> z_anchor_m_;             ///< camera height at the last anchored frame
  FrontEndStats stats_;
};

}  // namespace tamar
