// The water mask (beyond the paper): features are kept off what lies below the horizon.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/core.hpp>
#include <random>

#include "tamar/estimator/water_mask.hpp"

namespace tamar {
namespace {

// A side-looking camera (optical axis horizontal, image y down) rolled and pitched by the waves.
Eigen::Matrix3d attitude(double yaw_rad, double tilt_x_rad, double tilt_z_rad) {
  Eigen::Matrix3d R_world_level;  // columns: cam x (east), cam y (down), cam z (north)
  R_world_level.col(0) = Eigen::Vector3d(1, 0, 0);
  R_world_level.col(1) = Eigen::Vector3d(0, 0, -1);
  R_world_level.col(2) = Eigen::Vector3d(0, 1, 0);
  return Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) * R_world_level *
         Eigen::AngleAxisd(tilt_x_rad, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(tilt_z_rad, Eigen::Vector3d::UnitZ());
}

// Each cell holds the verdict of the ray through its centre, whatever the attitude, and the
// horizon sits where the camera's attitude puts it.
TEST(WaterMask, EachCellIsTheVerdictOfItsCentreRay) {
  const PinholeRadtan cam = flea3Default();
  const double below_deg = 1.5;
  const int cell = 8;
  const WaterMask water(cam, below_deg, cell);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI), tilt(-0.15, 0.15);
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d R = attitude(yaw(rng), tilt(rng), tilt(rng));
    const cv::Mat m = water.mask(R);
    ASSERT_EQ(m.type(), CV_8UC1);
    ASSERT_EQ(m.cols, cam.width_px);
    ASSERT_EQ(m.rows, cam.height_px);
    int above = 0;
    for (int v = 0; v < cam.height_px; v += 5)
      for (int u = 0; u < cam.width_px; u += 7) {
        const Eigen::Vector2d centre((u / cell + 0.5) * cell - 0.5, (v / cell + 0.5) * cell - 0.5);
        const Eigen::Vector3d d = (R * cam.unproject(centre)).normalized();
        const bool keep = std::asin(std::clamp(d.z(), -1.0, 1.0)) >= -below_deg * M_PI / 180.0;
        // Rays within 1e-9 rad of the limit may go either way (asin against the sine's compare).
        if (std::abs(std::asin(std::clamp(d.z(), -1.0, 1.0)) + below_deg * M_PI / 180.0) < 1e-9) continue;
        EXPECT_EQ(m.at<std::uint8_t>(v, u), keep ? 255 : 0) << "trial " << trial << " at (" << u << ", " << v << ")";
        above += keep;
        ++checked;
      }
    EXPECT_GT(above, 0) << "trial " << trial;  // a side-looking camera sees both sky and water
    EXPECT_LT(above, (cam.height_px / 5 + 1) * (cam.width_px / 7 + 1)) << "trial " << trial;
  }
  EXPECT_GT(checked, 10000);
  // The one-off function, with cells of another size: each 4 px cell is its centre ray's verdict.
  const Eigen::Matrix3d R = attitude(0.3, 0.05, -0.02);
  const cv::Mat fine = belowHorizonMask(cam, R, below_deg, 4);
  int fine_checked = 0;
  for (int v = 0; v < cam.height_px; v += 3)
    for (int u = 0; u < cam.width_px; u += 5) {
      const Eigen::Vector2d centre((u / 4 + 0.5) * 4 - 0.5, (v / 4 + 0.5) * 4 - 0.5);
      const double elevation = std::asin(std::clamp((R * cam.unproject(centre)).normalized().z(), -1.0, 1.0));
      if (std::abs(elevation + below_deg * M_PI / 180.0) < 1e-9) continue;
      EXPECT_EQ(fine.at<std::uint8_t>(v, u), elevation >= -below_deg * M_PI / 180.0 ? 255 : 0) << "(" << u << ", " << v << ")";
      ++fine_checked;
    }
  EXPECT_GT(fine_checked, 10000);
  EXPECT_GT(cv::countNonZero(fine != water.mask(R)), 0);  // the cell size is honoured: the edges differ
}

// Level, the horizon crosses the image at the principal point's row, and the mask's edge lies
// below it by the angle asked for (to within a cell).
TEST(WaterMask, TheEdgeLiesTheAngleBelowTheHorizon) {
  const PinholeRadtan cam = flea3Default();
  for (const double below_deg : {0.5, 1.5, 5.0}) {
    const cv::Mat m = WaterMask(cam, below_deg).mask(attitude(1.0, 0.0, 0.0));
    const int u = static_cast<int>(cam.cx_px);
    int edge = -1;
    for (int v = 0; v < cam.height_px; ++v)
      if (m.at<std::uint8_t>(v, u) == 0) {
        edge = v;
        break;
      }
    // Undistorted, a ray below_deg below the horizon on the central column: v = cy + f tan(angle),
    // then distorted (radtan) back into the image.
    const auto px = cam.project(Eigen::Vector3d(0.0, std::tan(below_deg * M_PI / 180.0), 1.0));
    ASSERT_TRUE(px.has_value());
    EXPECT_NEAR(edge, px->y(), 8.0) << below_deg << " deg";
  }
}

}  // namespace
}  // namespace tamar
