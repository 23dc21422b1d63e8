// Sensor message types consumed by the estimator, and the pose estimate it emits.
//
// Plain structs: no behaviour beyond a validity check. Frames and units are in the names and
// comments; conventions are stated once in docs/conventions.md. All timestamps are int64_t
// nanoseconds on the one Tamar clock (simulation time, or host monotonic time on the bench).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <string>
#include <string_view>

namespace tamar {

/// Nanoseconds on the Tamar clock.
using TimeNs = std::int64_t;

constexpr TimeNs kNsPerSecond = 1'000'000'000;
inline double nsToSeconds(TimeNs t_ns) { return static_cast<double>(t_ns) * 1e-9; }
inline TimeNs secondsToNs(double t_s) { return static_cast<TimeNs>(t_s * 1e9 + (t_s >= 0 ? 0.5 : -0.5)); }

/// The frame an IMU triad is expressed in.
enum class ImuFrame {
  kImuBody,   ///< right-handed IMU body frame (after the SiIMU02 axis map M, det M = -1)
  kSiimu02,   ///< the SiIMU02's own left-handed output axes 1+, 2+, 3+
};
std::string_view toString(ImuFrame f);

/// One inertial sample.
struct ImuSample {
  TimeNs t_ns = 0;                                      ///< sample time
  Eigen::Vector3d gyro_radps = Eigen::Vector3d::Zero();  ///< angular rate (rad/s) in `frame`
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();  ///< specific force incl. gravity (m/s^2) in `frame`
  ImuFrame frame = ImuFrame::kImuBody;
  std::uint32_t sequence = 0;                            ///< source message counter (unwrapped)

  /// True when every field is usable; otherwise `why` (if given) says which field and why.
  bool valid(std::string* why = nullptr) const;
};

/// One camera image.
struct CameraFrame {
  TimeNs t_ns = 0;             ///< mid-exposure time
  std::uint64_t frame_id = 0;  ///< source frame counter (unwrapped)
  double exposure_s = 0.0;     ///< exposure duration (s); 0 when unknown
  cv::Mat image;               ///< CV_8UC1 (grey) or CV_8UC3 (BGR); distorted, as the lens delivers it

  bool valid(std::string* why = nullptr) const;
};

/// GPS fix quality, as NMEA GGA reports it.
enum class GpsQuality { kNoFix = 0, kGps = 1, kDgps = 2, kRtkFixed = 4, kRtkFloat = 5, kEstimated = 6, kSimulated = 8 };
std::string_view toString(GpsQuality q);

/// One GPS fix in WGS84.
struct GpsFix {
  TimeNs t_ns = 0;               ///< time of the fix (receiver measurement epoch on the Tamar clock)
  bool fix_valid = false;        ///< receiver says the fix is usable (RMC status A)
  GpsQuality quality = GpsQuality::kNoFix;
  double latitude_deg = 0.0;     ///< WGS84 latitude (deg, north positive)
  double longitude_deg = 0.0;    ///< WGS84 longitude (deg, east positive)
  double altitude_m = 0.0;       ///< height above the WGS84 ellipsoid (m)
  double speed_over_ground_mps = 0.0;  ///< (m/s), >= 0
  double course_over_ground_deg = 0.0; ///< true course (deg, clockwise from north, [0, 360))
  double hdop = 99.0;            ///< horizontal dilution of precision (unitless)
  int satellites = 0;            ///< satellites used in the fix

  bool valid(std::string* why = nullptr) const;
};

/// What the estimator knows about its own state.
enum class TrackingStatus {
  kInitialising,  ///< not enough views or GPS yet
  kTracking,      ///< visual odometry carries the pose (GPS absent)
  kGpsAnchored,   ///< GPS valid: trajectory anchored to it
  kDegraded,      ///< an estimate, but weak (few inliers, no parallax, pure rotation)
  kLost,          ///< no usable estimate
};
std::string_view toString(TrackingStatus s);

/// How much a pose estimate can be trusted.
struct PoseQuality {
  int inliers = 0;                 ///< features consistent with the estimate
  int tracks = 0;                  ///< features offered to the solver
  double parallax_deg = 0.0;       ///< median unrotated parallax of the inliers (deg)
  double condition_number = 0.0;   ///< of the translation system; large = ill-conditioned
};

/// One estimate per camera frame.
struct PoseEstimate {
  TimeNs t_ns = 0;                                   ///< time of the frame it belongs to
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();  ///< maps camera coordinates into world (ENU)
  TrackingStatus status = TrackingStatus::kInitialising;
  PoseQuality quality;

  bool valid(std::string* why = nullptr) const;
};

}  // namespace tamar
