// The peer estimators behind the same Odometry interface as ours, fed the very same streams:
// keyframe, map-based monocular VO as the field builds it (keyframe_vo.hpp), in two variants:
//   "essential5pt": vision only (OpenCV 5-point, PnP; rotation from vision);
//   "opengv2pt":    with the gyro's rotation (OpenGV 2-point relative and absolute problems).
// Both are exactly as informed as ours: the same tracker (with longer tracks: a map needs them),
// the same water mask, the same front end (attitude from gravity, heading from the course over
// ground, the GPS anchor while the fix is valid). Scale and registration: a similarity of the
// keyframes to their GPS anchors while GPS is valid (registration.hpp); in the outage the map
// carries the scale (`scale: map`) — or, for comparison, the last speed over ground does
// (`scale: sog`, the classic "scale from an outside source").
#pragma once

#include <Eigen/Geometry>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/estimator/feature_tracker.hpp"
#include "tamar/peers/anchored_output.hpp"
#include "tamar/peers/frame_tracks.hpp"
#include "tamar/estimator/front_end.hpp"
#include "tamar/estimator/odometry.hpp"
#include "tamar/peers/keyframe_vo.hpp"
#include "tamar/peers/registration.hpp"

namespace tamar::peers {

enum class PeerScale { kMap, kSog };
std::string_view toString(PeerScale s);
PeerScale peerScaleFromString(const std::string& s);  ///< "map" | "sog"; throws std::invalid_argument

struct PeerOptions {
  PinholeRadtan camera = flea3Default();
  FrontEndOptions front_end;        ///< ours (the wiring copies the paper's): holds R_cam_imu
  TrackerOptions tracker = [] {     ///< ours, with tracks that live until lost (a map needs them)
    TrackerOptions t;
    t.max_track_frames = 400;
    t.klt_reference_frames = 20;     // bounds long tracks' drift, and checks the tracks it holds
    t.reference_replaces_fb = true;  // (docs/tamar.md: 20 + 10 runs on two routes)
    t.klt_reference_levels = 0;      // seeded within a pixel: the finest level alone (docs/estimator.md §5)
    t.klt_reference_views = 3;       // a track keeps its first view for 60 frames (docs/peers.md, "Thin maps and held reference views")
    return t;
  }();
  KeyframeVoOptions vo;
  PeerScale scale = PeerScale::kMap;
  /// What the keyframes are registered to while GPS is valid: `velocity` (default), the GPS
  /// track integrated from the receiver's velocity (speed and course over ground, as ours takes
  /// its scale and direction), started at the first anchor; `positions`, the GPS anchors
  /// themselves (1.5 m noise at 1 Hz: over the built-in routes' 8 s of GPS, a scale error of ~20 %).
  bool register_to_velocity = true;
  double registration_window_s = 60.0;  ///< keyframes of the last this many seconds of GPS fit the similarity
  /// > 0: each keyframe's pair weighs exp(-age / this) in the similarity fit (age from the newest
  /// keyframe), so that the scale and yaw handed to the outage are the map's current ones, not its
  /// mean over the window: a monocular map's scale and yaw walk while the GPS is valid (a young
  /// map's first keyframes most). 0: equal weights. 3 s: measured on 30 rendered runs
  /// (docs/peers.md, "The registration follows the map").
  double registration_time_constant_s = 3.0;
  int registration_min_keyframes = 5;
  double registration_min_extent_m = 5.0;  ///< GPS anchors must span this much
  /// essential5pt (whose rotations are the map's own; opengv2pt's are the gyro's): while GPS is
  /// valid, a registered map whose newest keyframe's attitude (in the world, through
  /// the registration) is further than this from the front end's (gravity and the course's
  /// heading: what every estimator outputs while the fix is valid) is discarded, and a new one
  /// started. essential5pt's two-view start can take the depth-reversed twin of the true motion (a
  /// backward step while yawing, points near for far): a consistent map that registers to the GPS
  /// track 150-180 deg off (docs/peers.md, "A reversed map"). An honest map disagrees by degrees.
  double registration_max_attitude_error_deg = 30.0;
  double water_mask_below_horizon_deg = 1.5;  ///< as VoOptions: the same mask as ours
  void validate() const;               ///< throws std::invalid_argument naming the field
  /// What decides the tracks (the wiring shares a FrameTracks between equal keys).
  FrameTracksKey frameTracksKey() const {
    return {camera, tracker, water_mask_below_horizon_deg, front_end};
  }
};

/// What a peer's map did over a run (for metrics.json).
struct PeerStats {
  std::size_t keyframes = 0;
  std::size_t map_points = 0;          ///< in the map now
  std::size_t map_points_created = 0;
  std::size_t far_points = 0;          ///< in the last adjustment (KeyframeVoOptions::far_points; 0 for opengv2pt)
  int map_losses = 0;
  std::size_t registrations = 0;       ///< similarity fits while GPS was valid
  int maps_discarded = 0;              ///< registered maps refused for their attitude (registration_max_attitude_error_deg)
  double scale = 0.0;                  ///< world metres per map unit, last fit
  std::map<std::string, int> vo_statuses;  ///< the map's own status, GPS or not
};

class PeerOdometry : public Odometry {
 public:
  /// `shared_tracks`: tracks shared with other estimators (frame_tracks.hpp; the caller makes
  /// sure their FrameTracksKey is this one's), or nullptr for its own.
  PeerOdometry(PeerMethod method, PeerOptions options = {}, std::shared_ptr<FrameTracks> shared_tracks = nullptr);
  PeerOdometry(const PeerOdometry&) = delete;  // a copy would share the tracker's state
  PeerOdometry& operator=(const PeerOdometry&) = delete;

  std::string name() const override;
  void addImu(const ImuSample& sample) override;
  void addGps(const GpsFix& fix, const Eigen::Vector3d& p_gps_in_world_m) override;
  PoseEstimate addFrame(const CameraFrame& frame) override;
  double reusedWorkMs() const override { return reused_ms_; }
  /// The pipeline after the tracker (what addFrame calls): tests feed synthetic tracks here.
  PoseEstimate addTracks(TimeNs t_ns, const std::vector<Track>& tracks);

  PeerStats stats() const;
  const KeyframeVo& vo() const { return vo_; }

 private:
  void refitRegistration(TimeNs t_ns);
  /// After a refit: discard the map if its attitude disagrees with the front end's (options).
  void checkRegisteredAttitude(const Eigen::Matrix3d& R_map_cam, const Eigen::Matrix3d& R_world_cam_front_end);
  PoseEstimate outagePose(TimeNs t_ns, const VoResult& vo, const Eigen::Matrix3d& R_wc_gyro);

  PeerMethod method_;
  PeerOptions options_;
  FrontEnd front_end_;
  std::shared_ptr<FrameTracks> frame_tracks_;
  double reused_ms_ = 0.0;
  KeyframeVo vo_;
  TimeNs prev_t_ns_ = -1;
  AnchoredOutput output_;

  struct KeyframeAnchor {
    std::size_t record = 0;
    TimeNs t_ns = 0;
    Eigen::Vector3d p_in_world_m;
  };
  std::vector<KeyframeAnchor> anchors_;
  std::optional<Eigen::Vector3d> gps_track_m_;  ///< the velocity-integrated GPS track at the last frame
  std::optional<MapToWorld> registration_;
  std::size_t registrations_ = 0;
  int maps_discarded_ = 0;
  Eigen::Vector3d prev_p_map_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_step_dir_world_ = Eigen::Vector3d::Zero();
  std::map<std::string, int> vo_statuses_;
};

}  // namespace tamar::peers
