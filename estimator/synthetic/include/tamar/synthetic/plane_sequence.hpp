// A renderer-free synthetic image sequence: textured planes at several depths (a near quay, mid
// banks, far hills) warped into a side-looking camera by its true poses (OpenCV homographies),
// with gyro samples from the same motion and GPS positions of the camera.
//
// World frame of this generator: the camera's initial axes (x right, y down, z into the scene);
// the camera moves along +x at `speed_mps` with sinusoidal sway, heave and wave rotation.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/estimator/messages.hpp"

namespace tamar::synthetic {

struct PlaneSequenceOptions {
  double duration_s = 3.0;
  double frame_rate_hz = 15.0;
  double imu_rate_hz = 200.0;
  double gps_rate_hz = 5.0;
  double speed_mps = 3.0;                       ///< along the camera x axis (5.8 kn)
  std::vector<double> plane_depths_m = {2000.0, 60.0, 20.0, 8.0};  ///< image bands top to bottom
  double roll_amplitude_rad = 0.02;             ///< wave rotation amplitudes (about cam z, x, y)
  double pitch_amplitude_rad = 0.015;
  double yaw_amplitude_rad = 0.01;
  double heave_amplitude_m = 0.05;
  double image_noise_grey = 2.0;                ///< Gaussian noise added to each image (grey levels)
  Eigen::Matrix3d R_cam_imu = Eigen::Matrix3d::Identity();
  PinholeRadtan camera = [] {  // the Flea3 geometry without distortion (warps are homographies)
    PinholeRadtan c = flea3Default();
    c.k1 = c.k2 = c.p1 = c.p2 = 0.0;
    return c;
  }();
  std::uint64_t seed = 1;

  void validate() const;  ///< throws std::invalid_argument naming the field
};

struct PlaneSequence {
  std::vector<CameraFrame> frames;               ///< CV_8UC1
  std::vector<Eigen::Matrix3d> R_world_cam;      ///< true, per frame
  std::vector<Eigen::Vector3d> p_cam_in_world;   ///< true, per frame
  std::vector<ImuSample> imu;                    ///< gyro in the imu frame (accel = gravity only, world -y up)
  std::vector<TimeNs> gps_t_ns;                  ///< GPS epochs
  std::vector<Eigen::Vector3d> gps_p_in_world;   ///< camera position at the GPS epochs (no noise)
  std::vector<double> gps_speed_mps;            ///< horizontal speed over ground (m/s)
  std::vector<double> gps_course_deg;           ///< course over ground (deg, clockwise from north)
  PinholeRadtan camera;

};

PlaneSequence makePlaneSequence(const PlaneSequenceOptions& options);

/// The true motion of the generator (also used by makePlaneSequence).
Eigen::Matrix3d planeSequenceRotation(const PlaneSequenceOptions& o, double t_s);
Eigen::Vector3d planeSequencePosition(const PlaneSequenceOptions& o, double t_s);

}  // namespace tamar::synthetic
