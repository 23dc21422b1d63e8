// The Flea3's sensor applied to an ideal rendered frame: motion blur over the exposure, optical
// blur (the lens's anti-aliasing), vignetting, auto exposure/gain with a lag, shot and read noise,
// 8-bit quantisation. Seeded per frame. docs/rendering.md ("The sensor") gives the model.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/sim/camera_sensor.hpp"

namespace tamar::scenes {

struct RenderedFrame;

/// What the sensor did to one frame (for tests and stats).
struct ExposureReport {
  double gain = 1.0;             ///< linear gain applied
  double blur_max_px = 0.0;      ///< longest motion-blur streak in the frame
  std::uint64_t noise_seed = 0;  ///< the frame's noise seed
};

/// Motion of the camera over one exposure: T_start_end = pose at the end of the exposure in the
/// camera frame at its start. Identity: no blur.
Eigen::Isometry3d exposureMotion(const Eigen::Isometry3d& T_world_cam_a, double t_a_s,
                                 const Eigen::Isometry3d& T_world_cam_b, double t_b_s, double exposure_s);

/// One sensor. Stateful only in its auto-exposure gain, which follows frames in time order.
class CameraSensor {
 public:
  /// Throws std::invalid_argument for invalid options.
  CameraSensor(const sim::CameraSensorOptions& options, const PinholeRadtan& camera, std::uint64_t seed);

  /// Exposes frame.bgr / frame.grey in place (depth and labels stay ideal) at time t_s, the
  /// camera having moved by T_start_end over the exposure.
  ExposureReport expose(RenderedFrame& frame, double t_s, const Eigen::Isometry3d& T_start_end);

  /// The noise model: standard deviation (grey levels, 0..255) of one pixel of mean `level`
  /// (grey levels) at linear gain `gain`.
  double noiseSigma(double level, double gain) const;

  const sim::CameraSensorOptions& options() const { return o_; }

 private:
  cv::Mat motionBlur(const cv::Mat& bgr, const cv::Mat& depth_m, const Eigen::Isometry3d& T_start_end,
                     double* max_px) const;
  sim::CameraSensorOptions o_;
  PinholeRadtan camera_;
  std::uint64_t seed_;
  cv::Mat vignette_;            ///< CV_32F gain per pixel
  cv::Mat vignette_small_;      ///< vignette_ at the auto exposure's 1/8 scale (made on first use)
  std::vector<float> normals_;  ///< N(0, 1) table, seeded once; frames draw offsets into it
  double gain_ = -1.0;          ///< < 0 until the first frame
  double last_t_s_ = 0.0;
};

}  // namespace tamar::scenes
