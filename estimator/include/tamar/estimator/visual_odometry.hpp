// The paper's estimator behind the Odometry interface ("paper"): gyro orientation (eq. 1),
// feature tracking, translation with known rotation (eqs. 5, 10, 11) inside MLESAC (III-B,
// eq. 15), Gauss-Newton window refinement (III-C, eq. 16), scale from the GPS speed over ground.
//
// Feed IMU samples, GPS fixes and frames in time order (the wiring layer interleaves them by
// timestamp). One PoseEstimate per frame:
//  - initialising: no orientation yet, heading not aligned, or no position to start from;
//  - gps_anchored: a valid fix is recent: position = the fix, extrapolated by the GPS velocity;
//  - tracking: GPS lost, VO carries on from the last anchored views with the last speed over
//    ground as the scale prior;
//  - degraded: an estimate, but weak (few inliers; no parallax / pure rotation: no translation
//    is invented, the position is held);
//  - lost: no usable estimate (no tracks, bad frame); the last position is repeated.
// When GPS returns the trajectory re-anchors to it; already-emitted poses are never rewritten.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/estimator/feature_tracker.hpp"
#include "tamar/estimator/front_end.hpp"
#include "tamar/estimator/gps_anchor.hpp"
#include "tamar/estimator/mlesac.hpp"
#include "tamar/estimator/odometry.hpp"
#include "tamar/estimator/orientation_integrator.hpp"
#include "tamar/estimator/water_mask.hpp"
#include "tamar/estimator/window_refiner.hpp"

namespace tamar {

struct VoOptions {
  PinholeRadtan camera = flea3Default();
  OrientationOptions orientation;   ///< holds R_cam_imu
  TrackerOptions tracker;
  MlesacOptions mlesac;
  RefinerOptions refiner;
  cv::Mat mask;                     ///< optional CV_8UC1 (0 = water/sky/hull), camera size
  /// Beyond the paper: rays more than this far below the horizon (from the gyro attitude) are
  /// water and are masked every frame; <= 0 turns it off.
  double water_mask_below_horizon_deg = 1.5;

  /// Attitude of the IMU in world at the first sample. Unset: roll and pitch from gravity (the
  /// first accelerometer sample) and yaw from the GPS course over ground at the first moving fix,
  /// assuming the body x axis points along the course (`R_body_imu` maps imu into body).
  std::optional<Eigen::Matrix3d> R_world_imu_initial;
  Eigen::Matrix3d R_body_imu = Eigen::Matrix3d::Identity();
  double min_heading_speed_mps = 0.5;   ///< slower fixes do not give a course

  double gps_timeout_s = 1.5;       ///< a valid fix older than this no longer anchors
  /// Beyond the paper: the speed over ground that scales the outage, and the crab angle (GPS
  /// course minus camera heading) that with the gyro heading gives its direction, are averaged
  /// over the last N fixes. One fix carries the sway and speed noise of that instant (degrees,
  /// a few percent), which would bias the whole outage. 1 = the paper's last reading.
  int velocity_smoothing_fixes = 5;
  int gps_smoothing_fixes = 4;      ///< anchor = mean of the last N fixes carried by the GPS velocity
  double gps_smoothing_window_s = 4.5;  ///< fixes older than this (before the last) are not averaged
  double min_parallax_deg = 0.15;   ///< 90th-percentile unrotated parallax below this: no translation
  int min_inliers = 12;             ///< fewer: degraded
  int min_tracks = 6;               ///< fewer correspondences: lost
  double bearing_sigma_rad = 1.5e-3;      ///< image noise as an angle (about 1 px)
  /// Constant-velocity prior on each new position, across the track (m per frame). Firm on
  /// purpose: for a side-looking narrow-field camera the cross-track is the optical axis, which
  /// the images observe weakly and with bias (bas-relief; docs/estimator.md, "Scale").
  double motion_prior_sigma_m = 0.05;
  /// Along track: the speed-over-ground scale (m). Tight on purpose: with near-collinear motion the
  /// rows carry no true information along the track, only noise that pulls towards the home views
  /// (docs/estimator.md, "Scale"), so the speed must set the scale, as the paper does.
  double along_track_sigma_m = 1e-3;
  /// Beyond the paper: the boat stays on the water, so during an outage the camera's height is
  /// held at its height at the last GPS-anchored view, with this standard deviation (m; waves,
  /// heave). Without it the vertical component of the VO steps random-walks (metres over a
  /// route). <= 0 turns it off (then the vertical is free like the cross-track, motion_prior_sigma_m).
  double height_sigma_m = 0.1;
  bool refine = true;               ///< eq. 16 window refinement (the last 3 views)
  int refine_window = 3;

  bool estimate_gyro_bias = true;   ///< while static (beyond the paper)
  double static_window_s = 1.0;
  double static_gyro_std_radps = 0.004;
  double static_accel_std_mps2 = 0.05;
  double gravity_time_constant_s = 20.0;    ///< roll and pitch held to gravity (FrontEndOptions; 0 = off)
  double gravity_max_deviation_mps2 = 1.0;

  bool collect_map_points = false;  ///< triangulate inliers for the viewing-only map
  double max_map_depth_m = 2000.0;

  void validate() const;  ///< throws std::invalid_argument naming the field
  /// The shared front end's part of these options (also what `deadreckoning` and `tamar` take).
  FrontEndOptions frontEnd() const;
};

/// Counters of recoveries and events (nothing is dropped silently).
struct VoStats {
  std::size_t frames = 0;
  std::size_t bad_frames = 0;        ///< invalid image or timestamp: status lost
  std::size_t out_of_order = 0;      ///< messages older than the last one of their kind: ignored
  std::size_t invalid_imu = 0;
  std::size_t gps_invalid = 0;       ///< fixes marked invalid / unusable
  std::size_t reanchors = 0;         ///< GPS regained after VO-only frames
  double last_reanchor_jump_m = 0.0; ///< VO position error revealed at the last re-anchor
  std::size_t degenerate_frames = 0; ///< no parallax: translation held
  std::size_t bias_updates = 0;
};

/// Wall-clock cost of the last frame by stage (ms, steady clock); for benchmarks and logs only,
/// never read by the estimator.
struct VoTimings {
  double tracking_ms = 0.0;
  double solving_ms = 0.0;     ///< correspondences, MLESAC, translation solve
  double refinement_ms = 0.0;  ///< eq. 16 window
};

class VisualOdometry : public Odometry {
 public:
  explicit VisualOdometry(VoOptions options = {});

  std::string name() const override { return "paper"; }
  void addImu(const ImuSample& sample) override;
  void addGps(const GpsFix& fix, const Eigen::Vector3d& p_gps_in_world_m) override;
  PoseEstimate addFrame(const CameraFrame& frame) override;

  /// The counters, with the front end's (invalid IMU, out-of-order, invalid GPS, bias updates).
  VoStats stats() const;
  const VoTimings& lastTimings() const { return timings_; }
  const Eigen::Vector3d& gyroBias() const { return front_.gyroBias(); }
  const std::vector<Eigen::Vector3d>& mapPoints() const { return map_points_; }
  const FeatureTracker& tracker() const { return tracker_; }
  const VoOptions& options() const { return options_; }

 private:
  struct StoredObs {  ///< an inlier of the view's own solve, kept for the eq. 16 window
    std::int64_t home_frame;
    Eigen::Vector3d m_home, m_cur;
  };
  struct View {
    std::vector<StoredObs> inliers;
    std::int64_t frame_index = 0;
    TimeNs t_ns = 0;
    Eigen::Matrix3d R_world_cam = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p_cam_in_world = Eigen::Vector3d::Zero();
    bool gps_anchored = false;
  };

  /// One frame's working set, from stage to stage of addFrame.
  struct FrameSolve {
    TimeNs t_ns = 0;
    Eigen::Matrix3d R_world_cam = Eigen::Matrix3d::Identity();  ///< the gyro orientation
    std::vector<KnownView> known;       ///< views_ as the solvers take them
    std::vector<Correspondence> corrs;  ///< tracks whose home view has a known pose
    std::vector<double> parallax_rad;   ///< per correspondence: its unrotated parallax
    std::vector<char> inlier;           ///< per correspondence
    Eigen::Vector3d p_pred = Eigen::Vector3d::Zero();  ///< the motion prior's position
    PositionPrior prior;
    View cur;                           ///< the view being made
    TrackingStatus status = TrackingStatus::kTracking;
    PoseQuality q;
    double refinement_ms = 0.0;
  };

  // The stages of addFrame, in order.
  std::optional<PoseEstimate> rejectFrame(const CameraFrame& frame);  ///< invalid or out of order: lost
  const std::vector<Track>& trackFeatures(const CameraFrame& frame, const Eigen::Matrix3d& R_world_cam);
  void gatherCorrespondences(const std::vector<Track>& tracks, FrameSolve& f) const;
  void predict(FrameSolve& f);                                ///< the motion prior
  void anchor(const Eigen::Vector3d& p_gps, FrameSolve& f);   ///< GPS-anchored: position given, inliers counted
  void solve(FrameSolve& f);                                  ///< VO only: lost, degenerate, or solved (+ refined)
  MlesacResult solveTranslation(FrameSolve& f);               ///< first pair by direction, else eq. 15 MLESAC
  void refine(FrameSolve& f);                                 ///< eq. 16 over the window
  void keepInliers(FrameSolve& f);                            ///< quality, stored inliers, map points
  PoseEstimate record(FrameSolve& f);                         ///< the view kept, the pose emitted

  PoseEstimate emit(TimeNs t, const Eigen::Matrix3d& R_world_cam, const Eigen::Vector3d& p, TrackingStatus st,
                    const PoseQuality& q);

  /// mapPoints() stops growing here (a memory bound: 12 MB of points).
  static constexpr std::size_t kMaxMapPoints = 500000;

  VoOptions options_;
  FrontEnd front_;  ///< attitude, gyro, heading alignment, anchoring, speed and crab (shared)
  FeatureTracker tracker_;
  std::optional<WaterMask> water_mask_;  ///< with water_mask_below_horizon_deg > 0
  TranslationMlesac mlesac_;
  WindowRefiner refiner_;

  bool had_vo_only_frames_ = false;
  std::deque<View> views_;         ///< the last max_track_frames views
  TimeNs last_frame_t_ = -1;
  PoseEstimate last_pose_;
  bool have_pose_ = false;
  std::optional<Eigen::Matrix3d> prev_R_world_cam_;  ///< of the last tracked frame
  std::optional<Eigen::Vector3d> v_dir_world_;       ///< unit direction of travel of the motion prior
  std::vector<Eigen::Vector3d> map_points_;
  VoStats stats_;
  VoTimings timings_;
};

}  // namespace tamar
