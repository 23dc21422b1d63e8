#include "tamar/estimator/messages.hpp"

#include <cmath>
#include <sstream>

namespace tamar {
namespace {

bool fail(std::string* why, const std::string& msg) {
  if (why != nullptr) *why = msg;
  return false;
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

}  // namespace

std::string_view toString(ImuFrame f) {
  switch (f) {
    case ImuFrame::kImuBody: return "imu_body";
    case ImuFrame::kSiimu02: return "siimu02";
  }
  return "unknown";
}

std::string_view toString(GpsQuality q) {
  switch (q) {
    case GpsQuality::kNoFix: return "no_fix";
    case GpsQuality::kGps: return "gps";
    case GpsQuality::kDgps: return "dgps";
    case GpsQuality::kRtkFixed: return "rtk_fixed";
    case GpsQuality::kRtkFloat: return "rtk_float";
    case GpsQuality::kEstimated: return "estimated";
    case GpsQuality::kSimulated: return "simulated";
  }
  return "unknown";
}

std::string_view toString(TrackingStatus s) {
  switch (s) {
    case TrackingStatus::kInitialising: return "initialising";
    case TrackingStatus::kTracking: return "tracking";
    case TrackingStatus::kGpsAnchored: return "gps_anchored";
    case TrackingStatus::kDegraded: return "degraded";
    case TrackingStatus::kLost: return "lost";
  }
  return "unknown";
}

bool ImuSample::valid(std::string* why) const {
  if (t_ns < 0) return fail(why, "ImuSample.t_ns is negative (" + std::to_string(t_ns) + ")");
  if (!finite(gyro_radps)) return fail(why, "ImuSample.gyro_radps is not finite");
  if (!finite(accel_mps2)) return fail(why, "ImuSample.accel_mps2 is not finite");
  // 2000 deg/s and 50 g are beyond any unit we model; larger values mean a decoding fault.
  if (gyro_radps.cwiseAbs().maxCoeff() > 35.0)
    return fail(why, "ImuSample.gyro_radps exceeds 35 rad/s (2000 deg/s)");
  if (accel_mps2.cwiseAbs().maxCoeff() > 500.0)
    return fail(why, "ImuSample.accel_mps2 exceeds 500 m/s^2 (50 g)");
  return true;
}

bool CameraFrame::valid(std::string* why) const {
  if (t_ns < 0) return fail(why, "CameraFrame.t_ns is negative (" + std::to_string(t_ns) + ")");
  if (image.empty()) return fail(why, "CameraFrame.image is empty");
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3)
    return fail(why, "CameraFrame.image must be CV_8UC1 or CV_8UC3 (type " + std::to_string(image.type()) + ")");
  if (!(exposure_s >= 0.0) || !std::isfinite(exposure_s))
    return fail(why, "CameraFrame.exposure_s must be finite and >= 0");
  return true;
}

bool GpsFix::valid(std::string* why) const {
  if (t_ns < 0) return fail(why, "GpsFix.t_ns is negative (" + std::to_string(t_ns) + ")");
  if (!(latitude_deg >= -90.0 && latitude_deg <= 90.0)) {
    std::ostringstream s;
    s << "GpsFix.latitude_deg out of [-90, 90] (" << latitude_deg << ")";
    return fail(why, s.str());
  }
  if (!(longitude_deg >= -180.0 && longitude_deg <= 180.0)) {
    std::ostringstream s;
    s << "GpsFix.longitude_deg out of [-180, 180] (" << longitude_deg << ")";
    return fail(why, s.str());
  }
  if (!std::isfinite(altitude_m)) return fail(why, "GpsFix.altitude_m is not finite");
  if (!(speed_over_ground_mps >= 0.0) || !std::isfinite(speed_over_ground_mps))
    return fail(why, "GpsFix.speed_over_ground_mps must be finite and >= 0");
  if (!(course_over_ground_deg >= 0.0 && course_over_ground_deg < 360.0))
    return fail(why, "GpsFix.course_over_ground_deg out of [0, 360)");
  if (!(hdop >= 0.0) || !std::isfinite(hdop)) return fail(why, "GpsFix.hdop must be finite and >= 0");
  if (satellites < 0) return fail(why, "GpsFix.satellites is negative");
  if (fix_valid && quality == GpsQuality::kNoFix)
    return fail(why, "GpsFix.fix_valid is set but quality is no_fix");
  return true;
}

bool PoseEstimate::valid(std::string* why) const {
  if (t_ns < 0) return fail(why, "PoseEstimate.t_ns is negative");
  if (!T_world_cam.matrix().allFinite()) return fail(why, "PoseEstimate.T_world_cam is not finite");
  const Eigen::Matrix3d R = T_world_cam.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6)
    return fail(why, "PoseEstimate.T_world_cam rotation is not orthonormal");
  if (R.determinant() < 0.0) return fail(why, "PoseEstimate.T_world_cam rotation has det < 0");
  if (quality.inliers < 0 || quality.tracks < 0 || quality.inliers > quality.tracks)
    return fail(why, "PoseEstimate.quality.inliers must be in [0, tracks]");
  return true;
}

}  // namespace tamar
