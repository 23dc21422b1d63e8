// The keyframe, map-based monocular VO both peers share (PTAM / ORB-SLAM's family, built from the
// field's libraries). They differ only where their methods differ:
//
//                     essential5pt (vision only)             opengv2pt (gyro rotation)
//   two views         cv::findEssentialMat + recoverPose     OpenGV 2-point TranslationOnly RANSAC
//   triangulation     cv::triangulatePoints                  opengv::triangulation::triangulate2
//   frame tracking    cv::solvePnPRansac + solvePnPRefineLM  OpenGV absolute TWOPT (R known) + refit
//   local BA (Ceres)  poses and points                       positions and points (R held)
//
// Pipeline, per frame: track the live map points (a map point is a feature track triangulated
// between keyframes); take a keyframe when the median de-rotated parallax since the last one
// reaches `keyframe_parallax_deg`, after `keyframe_max_frames`, or when few map points are left;
// at a keyframe, the two-view method against the last keyframe rejects outlier tracks, new points
// are triangulated from the oldest window keyframe that saw them, and the window of the last
// `window_keyframes` is bundle-adjusted; points that leave the image or reproject badly are culled.
// The first two keyframes come from the two-view method alone; their baseline sets the map unit
// (from the GPS anchors when given, else the map's own last speed: scale is carried, not invented).
// The map frame is upright: its first keyframe takes the front end's attitude.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "tamar/estimator/feature_tracker.hpp"
#include "tamar/estimator/messages.hpp"
#include "tamar/peers/bundle_adjustment.hpp"
#include "tamar/peers/map_geometry.hpp"
#include "tamar/peers/relative_motion.hpp"

namespace tamar::peers {

enum class PeerMethod { kEssential5pt, kOpengv2pt };

struct KeyframeVoOptions {
  double keyframe_parallax_deg = 1.5;  ///< median de-rotated parallax since the last keyframe
  int keyframe_max_frames = 20;        ///< or this many frames (1 s at 20 fps)
  int keyframe_min_map_inliers = 60;   ///< or fewer map points tracked than this, once
  /// the parallax has reached keyframe_weak_parallax_deg (or while the window is not yet full).
  /// Without it a thin map (far banks) made a keyframe every other frame: a full window then spans
  /// a second of travel, its new points cannot be triangulated, the map stays thin, and the scale
  /// runs (docs/peers.md, "Thin maps and held reference views"). A young map keeps every other frame: its
  /// window loses nothing by it. 0 = every other frame, as before.
  double keyframe_weak_parallax_deg = 0.5;
  /// Local bundle adjustment window; its oldest bundle_adjustment.fixed_keyframes (4) are held.
  /// 4 of 12 in place of 2 of 8 (measured, docs/tamar.md "The gauge": tamar better on 7 of 8 rendered
  /// runs, opengv2pt on 5 of 7, both better on the mean; ORB-SLAM's local BA likewise holds the older keyframes that see
  /// the window's points, which ties the scale over a longer baseline).
  int window_keyframes = 12;
  /// Keyframes that left the window, up to this many, are held in the adjustment with their
  /// observations of the window's points: ORB-SLAM's fixed covisible keyframes, which tie the
  /// window's scale to the older, longer baselines its points were seen over. 0 = off.
  int covisible_keyframes = 0;
  /// Far points in the adjustment wherever it adjusts rotations (essential5pt; tamar with its gyro
  /// state): each track seen by two or more window keyframes that is no map point and whose
  /// de-rotated parallax stays under triangulation.min_parallax_deg enters as a hosted inverse-depth
  /// point (BaHostedPoint), so the hills and the skyline hold the rotations the bank points alone
  /// leave free. Frame tracking still uses the map points alone. false = off.
  bool far_points = true;
  int init_max_frames = 60;            ///< a bootstrap that finds no two-view motion restarts after this
  int min_init_points = 30;            ///< points the two first keyframes must triangulate
  int lost_after_frames = 10;          ///< consecutive frames without a pose: the map is lost
  double max_reprojection_px = 3.0;    ///< culling after bundle adjustment
  EssentialOptions essential;
  TranslationOnlyOptions translation;
  AbsolutePoseOptions absolute;
  TriangulationOptions triangulation;
  BundleAdjustmentOptions bundle_adjustment = [] {
    BundleAdjustmentOptions b;
    b.fixed_keyframes = 4;
    return b;
  }();
  /// Beyond the peers (`tamar` only; 0 = off, the peers' choice): the map is the world frame, started
  /// at the first position prior given to track(), and each keyframe's prior (the GPS track) enters
  /// the bundle adjustment with this standard deviation (m).
  double position_prior_sigma_m = 0.0;
  void validate() const;  ///< throws std::invalid_argument naming the field
  /// Sets every focal_px (thresholds in pixels -> normalised units) from the camera.
  void setFocal(double focal_px);
};

/// One frame's answer, in the map frame.
struct VoResult {
  TrackingStatus status = TrackingStatus::kInitialising;  ///< kTracking / kDegraded / kLost / kInitialising
  MapPose pose;
  int inliers = 0;   ///< map points consistent with the pose
  int tracks = 0;    ///< map points offered
  double parallax_deg = 0.0;  ///< median de-rotated parallax since the last keyframe
  bool keyframe = false;      ///< this frame became a keyframe
};

/// Every keyframe ever taken; poses are updated while it is in the adjustment window.
struct KeyframeRecord {
  TimeNs t_ns = 0;
  MapPose pose;
  int epoch = 0;  ///< map generation: a lost map starts a new one
};

class KeyframeVo {
 public:
  KeyframeVo(PeerMethod method, KeyframeVoOptions options = {});

  /// Tracks one frame. `R_world_cam_gyro`: the front end's attitude (opengv2pt needs it; both
  /// use it to de-rotate parallax and to set the map's first attitude). `p_hint_in_world`: the GPS
  /// anchor of this frame, when valid (sets the map unit at the first bootstrap only).
  /// `p_prior_in_world`: the position prior of this frame (used only with position_prior_sigma_m > 0).
  VoResult track(TimeNs t_ns, const std::vector<Track>& tracks, const std::optional<Eigen::Matrix3d>& R_world_cam_gyro,
                 const std::optional<Eigen::Vector3d>& p_hint_in_world,
                 const std::optional<Eigen::Vector3d>& p_prior_in_world = std::nullopt);

  /// The last bundle adjustment's window, as adjusted (tamar's information budget reads it).
  struct WindowProblem {
    std::vector<BaCamera> cameras;
    std::vector<Eigen::Vector3d> points;
    std::vector<BaObservation> observations;
    BaHostedPoints far;  ///< the far points (empty where they are not used)
  };
  const WindowProblem& lastWindow() const { return last_window_; }
  const KeyframeVoOptions& options() const { return options_; }
  /// tamar: the position priors are given in the world; the bundle adjustment takes them into the
  /// map through this rigid transform (p_map = R_map_world p_world + t), refitted by the caller.
  /// tamar: a keyframe's position prior may be revised after it was given (the GPS track between
  /// two fixes is known only once the second has come): called at each adjustment for every window
  /// keyframe that has a prior; nullopt keeps the one given.
  void setPriorRevision(std::function<std::optional<Eigen::Vector3d>(TimeNs)> revise) { revise_prior_ = std::move(revise); }
  void setWorldToMap(const Eigen::Matrix3d& R_map_world, const Eigen::Vector3d& t_map) {
    R_map_world_ = R_map_world;
    t_map_world_ = t_map;
  }

  const std::vector<KeyframeRecord>& keyframes() const { return records_; }
  std::size_t mapPoints() const { return points_.size(); }
  std::size_t mapPointsCreated() const { return points_created_; }
  /// Far points in the last adjustment (KeyframeVoOptions::far_points).
  std::size_t farPoints() const { return last_window_.far.points.size(); }
  int epoch() const { return epoch_; }
  /// Drop the map (a new epoch); the next frame starts a new one as the first was started: in
  /// the front end's attitude, its unit from the GPS anchors, nothing carried from this one.
  void discardMap();
  bool everInitialised() const { return ever_initialised_; }
  PeerMethod method() const { return method_; }
  /// tamar (bundle_adjustment.gyro_noise_rad_per_sqrt_s > 0): the gyro bias the adjustments
  /// estimated (camera axes, rad/s); zero otherwise.
  const GyroBias& gyroBias() const { return gyro_bias_; }

 private:
  using Obs = std::unordered_map<std::uint64_t, Eigen::Vector3d>;
  struct Keyframe {
    TimeNs t_ns = 0;
    MapPose pose;
    std::optional<Eigen::Matrix3d> R_gyro;      ///< the attitude the geometry used (bias-corrected with the gyro prior)
    std::optional<Eigen::Matrix3d> R_gyro_raw;  ///< the front end's, as given
    std::optional<Eigen::Vector3d> p_hint;
    std::optional<Eigen::Vector3d> p_prior;
    Obs obs;
    std::size_t record = 0;
  };
  struct Frame {
    TimeNs t_ns = 0;
    Obs obs;
    std::optional<Eigen::Matrix3d> R_gyro;      ///< as in Keyframe
    std::optional<Eigen::Matrix3d> R_gyro_raw;
    std::optional<Eigen::Vector3d> p_hint;
    std::optional<Eigen::Vector3d> p_prior;
  };

  VoResult bootstrap(const Frame& f);
  VoResult trackMap(const Frame& f);
  std::optional<RelativeMotion> twoView(const Keyframe& a, const Frame& f, const std::vector<std::uint64_t>& ids) const;
  double parallaxDeg(const Keyframe& kf, const Frame& f, const Eigen::Matrix3d& R_map_cur) const;
  MapPose predict(TimeNs t_ns, const std::optional<Eigen::Matrix3d>& R_gyro) const;
  void addKeyframe(const Frame& f, const MapPose& pose);
  void triangulateNew(const Keyframe& kf, const std::vector<std::uint64_t>& rejected);
  void adjustWindow();
  void cull(const Frame& f);
  /// The adjustment moves the keyframes' rotations (essential5pt; tamar with its gyro-bias state).
  bool rotationsAdjusted() const { return method_ == PeerMethod::kEssential5pt || gyroEstimated(); }
  bool farPointsUsed() const { return options_.far_points && rotationsAdjusted(); }
  /// The window's far points over its cameras (the window keyframe k is camera w0 + k), and their ids.
  BaHostedPoints collectFarPoints(const std::vector<BaCamera>& cams, std::size_t w0, std::vector<std::uint64_t>& ids) const;
  void keepFarPoints(const std::vector<BaCamera>& cams, std::size_t w0, const BaHostedPoints& far,
                     const std::vector<std::uint64_t>& ids);
  void clearMap();  ///< the window, points and counters (not the epoch, nor what a new map carries)
  void startMap(const Frame& f, const MapPose& pose);
  std::size_t pushKeyframe(const Frame& f, const MapPose& pose);
  void setLast(TimeNs t_ns, const MapPose& pose);
  bool gyroEstimated() const { return options_.bundle_adjustment.gyro_noise_rad_per_sqrt_s > 0.0; }
  std::optional<Eigen::Matrix3d> correctedAttitude(TimeNs t_ns, const std::optional<Eigen::Matrix3d>& R_raw) const;

  PeerMethod method_;
  KeyframeVoOptions options_;
  std::deque<Keyframe> window_;  ///< the last keyframes (bootstrap: the first one alone)
  std::deque<Keyframe> retired_;  ///< the last covisible_keyframes that left the window (oldest first)
  std::unordered_map<std::uint64_t, Eigen::Vector3d> points_;  ///< track id -> point in the map
  struct FarPoint {
    std::size_t host_record = 0;  ///< the keyframe record that hosts it
    double inverse_depth = 0.0;
    Eigen::Vector3d p_in_map = Eigen::Vector3d::Zero();  ///< the point, where inverse_depth > 0
  };
  std::unordered_map<std::uint64_t, FarPoint> far_;  ///< track id -> far point, as last adjusted
  std::unordered_set<std::uint64_t> far_rejected_;  ///< track ids whose far point reprojected badly
  std::vector<KeyframeRecord> records_;
  bool initialised_ = false;   ///< the current map has two keyframes and points
  bool ever_initialised_ = false;
  int epoch_ = 0;
  int frames_since_keyframe_ = 0;
  int failures_ = 0;
  std::size_t points_created_ = 0;
  std::optional<MapPose> last_pose_;
  TimeNs last_t_ns_ = -1;
  Eigen::Vector3d velocity_map_ = Eigen::Vector3d::Zero();  ///< map units per second, from keyframes
  bool have_velocity_ = false;
  /// The speeds (map units/s) of the last kSpeedSteps keyframe steps: a lost map's successor takes
  /// its unit from their median.
  static constexpr std::size_t kSpeedSteps = 10;
  std::deque<double> keyframe_speeds_;
  void rememberSpeed();
  WindowProblem last_window_;
  std::function<std::optional<Eigen::Vector3d>(TimeNs)> revise_prior_;
  Eigen::Matrix3d R_map_world_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_map_world_ = Eigen::Vector3d::Zero();
  GyroBias gyro_bias_;
};

}  // namespace tamar::peers
