#include "tamar/peers/frame_tracks.hpp"

#include <opencv2/imgproc.hpp>

#include "tamar/estimator/water_mask.hpp"

namespace tamar::peers {

FrameTracks::FrameTracks(const PinholeRadtan& camera, const TrackerOptions& tracker, double water_mask_below_horizon_deg)
    : camera_(camera), water_mask_below_horizon_deg_(water_mask_below_horizon_deg), tracker_(camera, tracker) {}

const std::vector<Track>* FrameTracks::track(const CameraFrame& frame, const std::optional<Eigen::Matrix3d>& R_wc_gyro) {
  if (!frame.valid() || frame.image.cols != camera_.width_px || frame.image.rows != camera_.height_px) return nullptr;
  cv::Mat grey = frame.image;
  if (grey.channels() == 3) cv::cvtColor(frame.image, grey, cv::COLOR_BGR2GRAY);
  std::optional<Eigen::Matrix3d> R_cur_prev;
  if (R_wc_gyro && prev_R_world_cam_gyro_) R_cur_prev = R_wc_gyro->transpose() * *prev_R_world_cam_gyro_;
  cv::Mat mask;
  if (R_wc_gyro && water_mask_below_horizon_deg_ > 0.0)
    mask = belowHorizonMask(camera_, *R_wc_gyro, water_mask_below_horizon_deg_);
  const auto& tracks = tracker_.track(grey, R_cur_prev, mask);
  if (R_wc_gyro) prev_R_world_cam_gyro_ = R_wc_gyro;
  return &tracks;
}

}  // namespace tamar::peers
