#include "tamar/estimator/water_mask.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace tamar {

WaterMask::WaterMask(const PinholeRadtan& camera, double below_horizon_deg, int cell_px)
    : width_px_(camera.width_px),
      height_px_(camera.height_px),
      cell_px_(std::max(1, cell_px)),
      gw_((camera.width_px + cell_px_ - 1) / cell_px_),
      gh_((camera.height_px + cell_px_ - 1) / cell_px_),
      min_sin_(std::sin(-below_horizon_deg * M_PI / 180.0)) {
  m_cell_.reserve(static_cast<std::size_t>(gw_) * static_cast<std::size_t>(gh_));
  for (int r = 0; r < gh_; ++r)
    for (int c = 0; c < gw_; ++c)
      m_cell_.push_back(camera.unproject(Eigen::Vector2d((c + 0.5) * cell_px_ - 0.5, (r + 0.5) * cell_px_ - 0.5)));
}

cv::Mat WaterMask::mask(const Eigen::Matrix3d& R_world_cam) const {
  cv::Mat coarse(gh_, gw_, CV_8UC1);
  auto m = m_cell_.cbegin();
  for (int r = 0; r < gh_; ++r)
    for (int c = 0; c < gw_; ++c, ++m) {
      const Eigen::Vector3d d = (R_world_cam * *m).normalized();  // world ENU, z up
      coarse.at<std::uint8_t>(r, c) = d.z() >= min_sin_ ? 255 : 0;
    }
  cv::Mat full;
  cv::resize(coarse, full, cv::Size(gw_ * cell_px_, gh_ * cell_px_), 0, 0, cv::INTER_NEAREST);
  return full(cv::Rect(0, 0, width_px_, height_px_)).clone();
}

cv::Mat belowHorizonMask(const PinholeRadtan& camera, const Eigen::Matrix3d& R_world_cam, double below_horizon_deg,
                         int cell_px) {
  return WaterMask(camera, below_horizon_deg, cell_px).mask(R_world_cam);
}

}  // namespace tamar
