// Ours ("tamar"): the paper's structure-less geometry (eq. 11 / eq. 16 rows with known rotation)
// inside a small filter whose state is what a boat's navigator needs, so that the images decide
// and the priors only regularise:
//
//   x = [p_cam_in_world (3), v_world (3), psi (heading correction, rad), beta (yaw-rate correction, rad/s)]
//
//  - direction of travel: every track gives the depth-free eq. 11 row (as the paper), over tracks
//    of up to `tracker.max_track_frames` frames (not 5), so the baselines have parallax and a
//    changing crab angle is measured, not frozen;
//  - scale on a straight leg: tracks whose baseline is long enough carry an inverse depth
//    triangulated from the filter's own (metric) positions; their bearing along the epipolar line
//    measures the length of the step ("flow against known depths"). While GPS is good the speed
//    over ground makes those depths metric; during an outage the scale passes from track to track;
//  - heading: R_world_cam = Rz(psi) R_gyro. Features with a known (small) inverse depth are a
//    visual compass (their flow is mostly rotation); while anchored the GPS course against the
//    image-measured direction of travel observes psi, and its drift gives the yaw-rate bias beta;
//  - motion prior: constant velocity with white acceleration (m/s^2, horizontal and vertical),
//    the heading correction as a random walk driven by beta, beta a slow random walk; the camera
//    height held near its anchored value (the boat floats).
// Per frame the share of the information that came from the images (against the prediction) is
// measured along the track, across it and on the heading: the information budget.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/estimator/feature_tracker.hpp"
#include "tamar/estimator/front_end.hpp"
#include "tamar/estimator/odometry.hpp"

namespace tamar {

struct TamarOptions {
  PinholeRadtan camera = flea3Default();
  /// Attitude, gyro propagation, heading alignment, GPS anchoring: shared with every estimator.
  FrontEndOptions front_end;
  TrackerOptions tracker = [] {
    TrackerOptions t;
    t.max_track_frames = 40;       ///< 2 s at 20 frames/s: baselines of metres, not decimetres
    return t;
  }();
  double water_mask_below_horizon_deg = 1.5;  ///< rays further below the horizon are water (<= 0: off)


  double bearing_sigma_rad = 1.5e-3;        ///< one pixel of the Flea3 (660 px focal)
  double gps_velocity_sigma_mps = 0.1;      ///< speed/course over ground, per horizontal axis
  double gps_position_sigma_m = 3.0;        ///< keeps the internal track near the fixes (weak)
  double accel_sigma_mps2 = 0.3;            ///< horizontal white acceleration: throttle, current, turns
  double vertical_accel_sigma_mps2 = 0.5;   ///< heave
  double height_sigma_m = 0.2;              ///< camera height about its anchored value (waves)
  double heading_sigma_rad = 0.05;          ///< initial heading correction (alignment from the course)
  double heading_random_walk_rad_rts = 2e-4;///< gyro angle random walk on the heading (rad/sqrt(s))
  double yaw_bias_sigma_radps = 1e-3;       ///< initial yaw-rate bias (prior)
  double yaw_bias_random_walk_radps_rts = 1e-6;  ///< bias instability (rad/s/sqrt(s))
  bool estimate_yaw_bias = true;
  double min_triangulation_baseline_m = 1.0;  ///< baseline across the ray before a depth is kept
  /// Baseline across the ray (m) at which a track's inverse depth is frozen and starts to give
  /// scale rows. Long: a noisy rho in the row's Jacobian shrinks the step it measures by
  /// rho^2 / (rho^2 + sigma^2) (regression dilution), and sigma falls with the baseline.
  double freeze_baseline_m = 4.0;
  double gate_sigma = 3.0;                  ///< innovation gate (whitened)
  int iterations = 2;                       ///< Gauss-Newton re-linearisations per frame
  int min_rows = 8;                         ///< fewer accepted rows: degraded (prediction only)

  void validate() const;  ///< throws std::invalid_argument naming the field
};

/// Shares (0..1) of the information from the images against the prediction (priors), averaged
/// over the frames of the outage (GPS absent) and over all tracked frames.
struct InformationBudget {
  double along_track = 0.0, cross_track = 0.0, heading = 0.0;
  std::size_t frames = 0;
};

struct TamarStats {
  std::size_t frames = 0, bad_frames = 0, out_of_order = 0;
  std::size_t reanchors = 0, degraded_frames = 0, rows_rejected = 0, rows_accepted = 0;
  double last_reanchor_jump_m = 0.0;
  InformationBudget outage;  ///< GPS absent
  InformationBudget all;     ///< every filtered frame
};

class TamarOdometry : public Odometry {
 public:
  explicit TamarOdometry(TamarOptions options = {});

  std::string name() const override { return "tamar"; }
  void addImu(const ImuSample& sample) override;
  void addGps(const GpsFix& fix, const Eigen::Vector3d& p_gps_in_world_m) override;
  PoseEstimate addFrame(const CameraFrame& frame) override;
  std::map<std::string, double> diagnostics() const override;

  const TamarStats& stats() const { return stats_; }
  /// The gyro's yaw-rate bias about world up as estimated (rad/s): what the gyro reads too much.
  double yawBiasRadps() const { return -x_(7); }
  double headingCorrectionRad() const { return x_(6); }
  const Eigen::Matrix<double, 8, 1>& state() const { return x_; }
  const TamarOptions& options() const { return options_; }

 private:
  using Vec8 = Eigen::Matrix<double, 8, 1>;
  using Mat8 = Eigen::Matrix<double, 8, 8>;
  struct View {
    TimeNs t_ns = 0;
    Eigen::Matrix3d R_world_cam = Eigen::Matrix3d::Identity();  ///< with the heading correction
    Eigen::Vector3d p_cam_in_world = Eigen::Vector3d::Zero();   ///< internal (filter) track
  };
  struct Depth {  ///< inverse depth along the home ray u = R_h m_h (X = s_h + u / rho)
    double rho = 0.0, sigma = 1e9, baseline_m = 0.0;
  };
  struct Row {  ///< one scalar whitened measurement r(x) ~ 0, linearised: r + J dx
    double r = 0.0;
    Eigen::Matrix<double, 1, 8> J;
    bool image = true;
    double h_factor = 1.0;  ///< its normal-matrix weight (< 1: errors-in-variables compensation)
  };

  void predict(double dt_s);
  void imageRows(const std::vector<Track>& tracks, const Eigen::Matrix3d& R_gyro, const Vec8& x, std::vector<Row>& rows) const;
  void priorRows(const Vec8& x, std::vector<Row>& rows, bool anchored, const std::optional<Eigen::Vector3d>& gps_p) const;
  int update(const std::vector<Track>& tracks, const Eigen::Matrix3d& R_gyro, bool anchored,
             const std::optional<Eigen::Vector3d>& gps_p);
  void triangulate(const std::vector<Track>& tracks, const View& cur);
  void measureBudget(const Mat8& info_images, const Mat8& P_pred, bool outage);
  PoseEstimate emit(TimeNs t, const Eigen::Matrix3d& R, const Eigen::Vector3d& p, TrackingStatus st,
                    const PoseQuality& q);

  TamarOptions options_;
  FrontEnd front_;
  FeatureTracker tracker_;

  bool filter_started_ = false;
  std::optional<Eigen::Vector3d> pending_gps_velocity_;  ///< a fresh fix's velocity, used once
  double z_anchor_m_ = 0.0;
  bool had_outage_frames_ = false;
  Eigen::Vector3d offset_world_ = Eigen::Vector3d::Zero();  ///< emitted = internal + offset

  Vec8 x_ = Vec8::Zero();
  Mat8 P_ = Mat8::Identity();
  std::map<std::int64_t, View> views_;             ///< by tracker frame index
  std::unordered_map<std::uint64_t, Depth> depth_; ///< by track id
  TimeNs last_frame_t_ = -1, last_filter_t_ = -1;
  std::optional<Eigen::Matrix3d> prev_R_gyro_;
  PoseEstimate last_pose_;
  TamarStats stats_;
};

}  // namespace tamar
