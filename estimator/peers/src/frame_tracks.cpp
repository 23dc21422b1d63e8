#include "tamar/peers/frame_tracks.hpp"

#include <chrono>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "tamar/estimator/water_mask.hpp"

namespace tamar::peers {

FrameTracks::FrameTracks(const PinholeRadtan& camera, const TrackerOptions& tracker, double water_mask_below_horizon_deg)
    : camera_(camera), tracker_(camera, tracker) {
  if (water_mask_below_horizon_deg > 0.0) water_mask_.emplace(camera_, water_mask_below_horizon_deg);
}

namespace {
bool sameAttitude(const std::optional<Eigen::Matrix3d>& a, const std::optional<Eigen::Matrix3d>& b) {
  return a.has_value() == b.has_value() && (!a || *a == *b);
}
}  // namespace

FrameTracks::Tracked FrameTracks::track(const CameraFrame& frame, const std::optional<Eigen::Matrix3d>& R_wc_gyro) {
  if (have_last_ && frame.t_ns == last_t_ns_ && frame.image.data == last_image_data_) {
    if (!sameAttitude(R_wc_gyro, last_R_world_cam_gyro_))
      throw std::logic_error("FrameTracks: one frame asked for with two attitudes (estimators that share tracks must "
                             "share their front-end options)");
    Tracked again = last_;
    again.reused = true;
    return again;
  }
  const auto t0 = std::chrono::steady_clock::now();
  have_last_ = true;
  last_t_ns_ = frame.t_ns;
  last_image_data_ = frame.image.data;
  last_R_world_cam_gyro_ = R_wc_gyro;
  last_ = Tracked{};
  if (!frame.valid() || frame.image.cols != camera_.width_px || frame.image.rows != camera_.height_px) return last_;
  cv::Mat grey = frame.image;
  if (grey.channels() == 3) cv::cvtColor(frame.image, grey, cv::COLOR_BGR2GRAY);
  std::optional<Eigen::Matrix3d> R_cur_prev;
  if (R_wc_gyro && prev_R_world_cam_gyro_) R_cur_prev = R_wc_gyro->transpose() * *prev_R_world_cam_gyro_;
  cv::Mat mask;
  if (R_wc_gyro && water_mask_) mask = water_mask_->mask(*R_wc_gyro);
  last_.tracks = &tracker_.track(grey, R_cur_prev, mask);
  if (R_wc_gyro) prev_R_world_cam_gyro_ = R_wc_gyro;
  last_.tracking_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return last_;
}

}  // namespace tamar::peers
