// `tamar`: our estimator, everything we know (docs/tamar.md). The paper's structure-less method
// cannot carry the scale along a straight leg (eq. 11 is degenerate for collinear motion,
// docs/estimator.md), so `tamar` keeps what the images do carry: a map of bank features.
//
//  - The same inputs as every estimator: the shared front end (attitude from gravity, heading
//    from the course, gyro bias while still, GPS anchoring), the same tracker (long tracks) and
//    water mask.
//  - The peers' keyframe map with the gyro's rotation (estimator/peers, the opengv2pt pipeline:
//    OpenGV 2-point relative and absolute problems, triangulation, Ceres local bundle adjustment),
//    but METRIC and IN THE WORLD from the start: while GPS is valid each keyframe's position has a
//    prior from the GPS track (the receiver's velocity integrated from the first anchor, as the
//    peers register to), so bank features are triangulated with GPS-true depths; in the outage the
//    map, and only the map, carries the scale and direction of travel (a change of speed or crab is
//    followed, not frozen).
//  - The boat's dynamics as a prior in the bundle adjustment (acceleration ~ N(0, accel_sigma_mps2)),
//    never a frozen velocity.
//  - Per run, the information budget: the share of the along- and cross-track information of each
//    outage keyframe that came from the images (information_budget.hpp). Heading is the gyro's:
//    the images do not estimate it (share 0, said so).
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/estimator/feature_tracker.hpp"
#include "tamar/peers/frame_tracks.hpp"
#include "tamar/estimator/front_end.hpp"
#include "tamar/estimator/odometry.hpp"
#include "tamar/peers/anchored_output.hpp"
#include "tamar/peers/keyframe_vo.hpp"
#include "tamar/peers/registration.hpp"

namespace tamar::ours {

struct TamarOptions {
  PinholeRadtan camera = flea3Default();
  FrontEndOptions front_end;       ///< the paper's (the wiring copies it): holds R_cam_imu
  TrackerOptions tracker = [] {    ///< ours, with tracks that live until lost (a map needs them)
    TrackerOptions t;
    t.max_track_frames = 400;
    t.klt_reference_frames = 20;     // bounds long tracks' drift, and checks the tracks it holds
    t.reference_replaces_fb = true;  // (docs/tamar.md: 20 + 10 runs on two routes)
    t.klt_reference_levels = 0;      // seeded within a pixel: the finest level alone (docs/estimator.md §5)
    t.klt_reference_views = 3;       // a track keeps its first view for 60 frames (docs/peers.md, "Thin maps and held reference views")
    return t;
  }();
  peers::KeyframeVoOptions vo = [] {  ///< the peers' pipeline, with tamar's additions switched on
    peers::KeyframeVoOptions v;
    v.position_prior_sigma_m = 0.5;          // the GPS track's relative error over a window (m)
    // The boat-dynamics prior (bundle_adjustment.accel_sigma_mps2) is off: measured, it shrank the
    // map once the GPS priors left the window (docs/tamar.md).
    return v;
  }();
  double water_mask_below_horizon_deg = 1.5;  ///< as VoOptions: the same mask as ours
  int registration_min_keyframes = 4;       ///< GPS keyframes before the yaw fit
  double registration_window_s = 60.0;      ///< GPS keyframes of the last this many seconds fit the yaw (as the peers)
  double registration_min_extent_m = 5.0;   ///< and the span they must have
  void validate() const;  ///< throws std::invalid_argument naming the field
  /// What decides the tracks (the wiring shares a FrameTracks between equal keys).
  peers::FrameTracksKey frameTracksKey() const {
    return {camera, tracker, water_mask_below_horizon_deg, front_end};
  }
};

/// What the images gave, over the outage's keyframes (metrics.json `information`).
struct TamarStats {
  std::size_t keyframes = 0;
  std::size_t map_points = 0;
  std::size_t map_points_created = 0;
  int map_losses = 0;
  std::size_t budget_keyframes = 0;      ///< outage keyframes with an information budget
  double along_images_share = 0.0;       ///< mean share of the along-track information from the images
  double cross_images_share = 0.0;       ///< across the track
  double heading_images_share = 0.0;     ///< always 0: the heading is the gyro's
  std::size_t outage_frames = 0;
  std::size_t outage_frames_from_map = 0;  ///< outage frames whose position the map tracked
  std::size_t registrations = 0;         ///< yaw fits of the map to the GPS track
  double yaw_correction_deg = 0.0;       ///< the last fit's yaw (world from the gyro's map)
  /// The gyro bias the bundle adjustment estimated (camera axes, rad/s; zero with the gyro prior off).
  Eigen::Vector3d gyro_bias_cam_radps = Eigen::Vector3d::Zero();
};

class TamarOdometry : public Odometry {
 public:
  /// `shared_tracks`: tracks shared with other estimators (peers/frame_tracks.hpp; the caller
  /// makes sure their FrameTracksKey is this one's), or nullptr for its own.
  explicit TamarOdometry(TamarOptions options = {}, std::shared_ptr<peers::FrameTracks> shared_tracks = nullptr);
  TamarOdometry(const TamarOdometry&) = delete;  // the map revises its priors through this object
  TamarOdometry& operator=(const TamarOdometry&) = delete;

  std::string name() const override { return "tamar"; }
  void addImu(const ImuSample& sample) override;
  void addGps(const GpsFix& fix, const Eigen::Vector3d& p_gps_in_world_m) override;
  PoseEstimate addFrame(const CameraFrame& frame) override;
  double reusedWorkMs() const override { return reused_ms_; }
  /// The pipeline after the tracker (what addFrame calls): tests feed synthetic tracks here.
  PoseEstimate addTracks(TimeNs t_ns, const std::vector<Track>& tracks);

  TamarStats stats() const;

 private:
  PoseEstimate outagePose(TimeNs t_ns, const peers::VoResult& vo, const Eigen::Matrix3d& R_wc_gyro);
  void accountBudget();
  void refitRegistration();

  TamarOptions options_;
  FrontEnd front_end_;
  std::shared_ptr<peers::FrameTracks> frame_tracks_;
  double reused_ms_ = 0.0;
  peers::KeyframeVo vo_;
  TimeNs prev_t_ns_ = -1;
  peers::AnchoredOutput output_;
  /// The GPS track of the current GPS segment: the receiver's velocity (world, m/s) at each fix,
  /// integrated by the trapezoid rule from the segment's first fix (linear between fixes; past the
  /// last one, its velocity held until the next comes and revises the priors). A velocity held
  /// between 1 Hz fixes lags an accelerating boat: ~4 % short on the built-in routes' start.
  struct GpsTrack {
    Eigen::Vector3d p0_m = Eigen::Vector3d::Zero();
    std::vector<std::pair<TimeNs, Eigen::Vector3d>> v_world_mps;  ///< per fix, in time order
    std::optional<Eigen::Vector3d> at(TimeNs t_ns) const;
  };
  GpsTrack gps_track_;
  bool gps_segment_open_ = false;
  /// The map is metric (the GPS priors) but its yaw is the gyro's, aligned once from a course
  /// that includes the crab: a rigid yaw + translation fit of the keyframes to the GPS track
  /// removes that offset (peers::fitMapToWorld without scale).
  struct KeyframeAnchor {
    std::size_t record = 0;
    TimeNs t_ns = 0;
  };
  std::vector<KeyframeAnchor> anchors_;
  peers::MapToWorld registration_;
  TamarStats stats_;
  double along_sum_ = 0.0, cross_sum_ = 0.0;
};

}  // namespace tamar::ours
