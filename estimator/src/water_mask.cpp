#include "tamar/estimator/water_mask.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace tamar {

cv::Mat belowHorizonMask(const PinholeRadtan& camera, const Eigen::Matrix3d& R_world_cam, double below_horizon_deg,
                         int cell_px) {
  cell_px = std::max(1, cell_px);
  const int gw = (camera.width_px + cell_px - 1) / cell_px;
  const int gh = (camera.height_px + cell_px - 1) / cell_px;
  const double min_sin = std::sin(-below_horizon_deg * M_PI / 180.0);
  cv::Mat coarse(gh, gw, CV_8UC1);
  for (int r = 0; r < gh; ++r) {
    for (int c = 0; c < gw; ++c) {
      const Eigen::Vector2d px((c + 0.5) * cell_px - 0.5, (r + 0.5) * cell_px - 0.5);
      const Eigen::Vector3d d = (R_world_cam * camera.unproject(px)).normalized();  // world ENU, z up
      coarse.at<std::uint8_t>(r, c) = d.z() >= min_sin ? 255 : 0;
    }
  }
  cv::Mat full;
  cv::resize(coarse, full, cv::Size(gw * cell_px, gh * cell_px), 0, 0, cv::INTER_NEAREST);
  return full(cv::Rect(0, 0, camera.width_px, camera.height_px)).clone();
}

}  // namespace tamar
