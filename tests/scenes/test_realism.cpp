// Issue 16's realism, measured: the water mirrors the world, the sensor's noise and blur follow
// their model, labels agree with depth, and every built-in route is corner-rich across the frame.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "tamar/scenes/camera_sensor.hpp"
#include "tamar/scenes/estuary.hpp"
#include "tamar/scenes/renderer.hpp"
#include "tamar/scenes/scene_options.hpp"
#include "tamar/sim/scenario.hpp"
#include "tamar/test/data.hpp"

namespace tamar::scenes {
namespace {

/// A camera at (0, 0, h) looking north (world +y), level.
Eigen::Isometry3d northCamera(double h) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = Eigen::Vector3d(1, 0, 0);
  T.linear().col(1) = Eigen::Vector3d(0, 0, -1);
  T.linear().col(2) = Eigen::Vector3d(0, 1, 0);
  T.translation() = Eigen::Vector3d(0, 0, h);
  return T;
}

TEST(Realism, CalmWaterMirrorsAKnownObject) {
  // A white box standing in the water 40 m north, 6 m tall; flat water (no surface).
  Estuary e;
  e.route_m = {{-10, 0}, {10, 0}};
  e.options.haze_visibility_m = 0.0;
  e.meshes.push_back(makeBox({0, 40, 3}, {8, 2, 6}, 0.0, Material::kTestWhite));
  const Eigen::Isometry3d T = northCamera(1.5);
  const PinholeRadtan cam = flea3Default();
  // Mirror of the box's middle (z = 3 -> -3) and a point of water beside it.
  const Eigen::Vector2d mirror = (*cam.project((T.inverse() * Eigen::Vector3d(0, 40, -3)).eval()));
  const Eigen::Vector2d beside = (*cam.project((T.inverse() * Eigen::Vector3d(12, 40, -3)).eval()));
  const Eigen::Vector2d above = (*cam.project((T.inverse() * Eigen::Vector3d(0, 40, 3)).eval()));
  auto grey = [](const RenderedFrame& f, const Eigen::Vector2d& p) {
    return cv::mean(f.grey(cv::Rect(static_cast<int>(p.x()) - 3, static_cast<int>(p.y()) - 3, 7, 7)))[0];
  };
  EstuaryRenderer with(e, cam);
  const RenderedFrame f = with.render(T, 0.0);
  e.options.reflections = false;
  EstuaryRenderer without(e, cam);
  const RenderedFrame g = without.render(T, 0.0);
  EXPECT_EQ(f.labels.at<std::uint8_t>(static_cast<int>(mirror.y()), static_cast<int>(mirror.x())), kLabelWater);
  EXPECT_EQ(f.labels.at<std::uint8_t>(static_cast<int>(above.y()), static_cast<int>(above.x())), kLabelStructure);
  // The mirror image is much brighter than the water beside it, and than the same water without
  // reflections; the water beside it is the same in both.
  EXPECT_GT(grey(f, mirror), grey(f, beside) + 25.0);
  EXPECT_GT(grey(f, mirror), grey(g, mirror) + 25.0);
  EXPECT_NEAR(grey(f, beside), grey(g, beside), 3.0);
  // Rows: the bright band below the waterline is the flipped band above it (about the base).
  const int base = static_cast<int>(std::lround((*cam.project((T.inverse() * Eigen::Vector3d(0, 40, 0)).eval())).y()));
  const int col = static_cast<int>(mirror.x());
  cv::Mat up = f.grey(cv::Rect(col - 2, base - 40, 5, 36)).clone(), down = f.grey(cv::Rect(col - 2, base + 5, 5, 36)).clone();
  cv::flip(down, down, 0);
  cv::Mat up_f, down_f;
  up.convertTo(up_f, CV_32F);
  down.convertTo(down_f, CV_32F);
  EXPECT_GT(cv::mean(down_f)[0], 0.25 * cv::mean(up_f)[0]);
}

RenderedFrame flatFrame(const PinholeRadtan& cam, int level) {
  RenderedFrame f;
  f.bgr = cv::Mat(cam.height_px, cam.width_px, CV_8UC3, cv::Scalar::all(level));
  cv::cvtColor(f.bgr, f.grey, cv::COLOR_BGR2GRAY);
  f.depth_m = cv::Mat(cam.height_px, cam.width_px, CV_32F, cv::Scalar(10.0f));
  return f;
}

TEST(Realism, SensorNoiseMatchesItsModel) {
  const PinholeRadtan cam = flea3Default();
  sim::CameraSensorOptions o;
  o.auto_exposure = false;
  o.vignetting = 0.0;
  o.psf_sigma_px = 0.0;
  o.motion_blur = false;
  for (const double gain : {1.0, 4.0}) {
    o.gain = gain;
    CameraSensor s(o, cam, 3);
    for (const int level : {15, 50}) {
      RenderedFrame f = flatFrame(cam, level);
      s.expose(f, 1.0, Eigen::Isometry3d::Identity());
      cv::Scalar mean, sd;
      cv::meanStdDev(f.bgr.reshape(1), mean, sd);
      const double model = s.noiseSigma(gain * level, gain);
      EXPECT_NEAR(mean[0], gain * level, 0.05 * model + 0.3) << "gain " << gain << " level " << level;
      EXPECT_NEAR(sd[0], model, 0.05 * model + 0.05) << "gain " << gain << " level " << level;
    }
  }
  // Seeded per frame: same time same noise; another time other noise.
  o.gain = 1.0;
  CameraSensor s(o, cam, 3);
  RenderedFrame a = flatFrame(cam, 100), b = flatFrame(cam, 100), c = flatFrame(cam, 100);
  s.expose(a, 2.0, Eigen::Isometry3d::Identity());
  s.expose(b, 2.0, Eigen::Isometry3d::Identity());
  s.expose(c, 2.05, Eigen::Isometry3d::Identity());
  EXPECT_EQ(cv::norm(a.bgr, b.bgr, cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(a.bgr, c.bgr, cv::NORM_L1), 1e5);
}

TEST(Realism, MotionBlurStreakHasTheLengthOfTheMotion) {
  const PinholeRadtan cam = flea3Default();
  sim::CameraSensorOptions o;
  o.auto_exposure = false;
  o.vignetting = 0.0;
  o.psf_sigma_px = 0.0;
  o.read_noise_e = 0.0;
  o.full_well_e = 1e7;  // (almost) no noise
  CameraSensor s(o, cam, 1);
  // A thin bright vertical line; the camera pans about its y axis by 10 px over the exposure.
  const double streak_px = 10.0;
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() = Eigen::AngleAxisd(streak_px / cam.fx_px, Eigen::Vector3d::UnitY()).toRotationMatrix();
  RenderedFrame f = flatFrame(cam, 0);
  cv::line(f.bgr, {400, 0}, {400, 599}, cv::Scalar::all(250), 1);
  const ExposureReport rep = s.expose(f, 1.0, motion);
  // The longest streak is at the image's edge (a pan moves the edges f (1 + x^2) theta).
  EXPECT_GE(rep.blur_max_px, streak_px - 0.5);
  EXPECT_LT(rep.blur_max_px, 1.6 * streak_px);
  const cv::Mat row = f.grey.row(300);
  int lit = 0;
  double sum = 0.0;
  for (int u = 0; u < row.cols; ++u) {
    lit += row.at<std::uint8_t>(u) > 5;
    sum += row.at<std::uint8_t>(u);
  }
  EXPECT_NEAR(lit, streak_px, 2.0);    // the line spread over the streak
  EXPECT_NEAR(sum, 250.0, 250.0 * 0.1);  // and its light conserved
}

TEST(Realism, LabelsAgreeWithDepth) {
  SceneOptions opt;
  const auto route = defaultRoute();
  const Estuary e = EstuaryGenerator(opt).generate(route, 5);
  const PinholeRadtan cam = flea3Default();
  EstuaryRenderer r(e, cam);  // flat water: the water plane is z = 0
  const Eigen::Vector2d t = (route[3] - route[2]).normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(2) = Eigen::Vector3d(-t.y(), t.x(), 0.0);
  T.linear().col(0) = Eigen::Vector3d(t.x(), t.y(), 0.0);
  T.linear().col(1) = T.linear().col(2).cross(T.linear().col(0));
  T.translation() = Eigen::Vector3d(route[2].x(), route[2].y(), 1.3);
  const RenderedFrame f = r.render(T, 0.0);
  int sky = 0, water = 0, water_off_plane = 0, sky_mismatch = 0;
  for (int v = 0; v < f.labels.rows; ++v)
    for (int u = 0; u < f.labels.cols; ++u) {
      const int k = f.labels.at<std::uint8_t>(v, u);
      const float d = f.depth_m.at<float>(v, u);
      if ((k == kLabelSky) != std::isinf(d)) ++sky_mismatch;
      if (k == kLabelSky) ++sky;
      if (k == kLabelWater) {
        ++water;
        const Eigen::Vector3d p = T * (d * cam.unproject({static_cast<double>(u), static_cast<double>(v)}));
        // Depth is read at the nearest canvas pixel: up to half a pixel (~6e-4 rad) off the ray.
        if (std::abs(p.z()) > 0.02 + 1e-3 * d) ++water_off_plane;
      }
    }
  EXPECT_EQ(sky_mismatch, 0);
  EXPECT_GT(sky, 10000);
  EXPECT_GT(water, 50000);
  EXPECT_LT(water_off_plane, water / 200) << "water pixels off the water plane";
  EXPECT_GT(cv::countNonZero(f.labels == kLabelLand), 5000);
}

TEST(Realism, EveryBuiltInRouteIsCornerRichAcrossTheFrame) {
  const std::filesystem::path dir = tamar::test::sourceDir() / "scenes/scenarios";
  for (const char* name : {"halton_quay", "calstock", "cotehele", "bohetherick"}) {
    const sim::Scenario sc = sim::loadScenario(dir / (std::string(name) + ".yaml"));
    const SceneOptions opt = loadSceneOptions(sc.scene, sc.source);
    const Estuary e = EstuaryGenerator(opt).generate(sc.route.waypoints_enu_m, 11);
    EstuaryRenderer r(e, sc.camera.intrinsics);
    r.setSensor(sc.camera.sensor, sc.camera.exposure_s, 11);
    // 30 s along the route, level, looking to port, 1.4 m above the water.
    const auto& w = sc.route.waypoints_enu_m;
    double s = 30.0 * sc.route.speed_kn * 1852.0 / 3600.0;
    std::size_t i = 0;
    while (i + 2 < w.size() && s > (w[i + 1] - w[i]).norm()) s -= (w[i + 1] - w[i]).norm(), ++i;
    const Eigen::Vector2d t = (w[i + 1] - w[i]).normalized();
    const Eigen::Vector2d p = w[i] + std::min(s, (w[i + 1] - w[i]).norm()) * t;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear().col(2) = Eigen::Vector3d(-t.y(), t.x(), 0.0);
    T.linear().col(0) = Eigen::Vector3d(t.x(), t.y(), 0.0);
    T.linear().col(1) = T.linear().col(2).cross(T.linear().col(0));
    T.translation() = Eigen::Vector3d(p.x(), p.y(), 1.4);
    const RenderedFrame f = r.render(T, 30.0);
    std::vector<cv::Point2f> corners;
    cv::goodFeaturesToTrack(f.grey, corners, 1000, 0.01, 8.0);
    bool cols[8] = {}, rows[6] = {};
    for (const auto& c : corners) cols[static_cast<int>(c.x * 8 / 800)] = rows[static_cast<int>(c.y * 6 / 600)] = true;
    const int nc = static_cast<int>(std::count(cols, cols + 8, true)), nr = static_cast<int>(std::count(rows, rows + 6, true));
    double far = 0.0;
    cv::Mat finite = f.depth_m < std::numeric_limits<float>::infinity();
    cv::minMaxLoc(f.depth_m, nullptr, &far, nullptr, nullptr, finite);
    std::printf("%s: %zu corners, spread %d/8 columns x %d/6 rows, farthest %.0f m\n", name, corners.size(), nc, nr, far);
    EXPECT_GE(corners.size(), 300u) << name;
    EXPECT_EQ(nc, 8) << name;
    EXPECT_GE(nr, 3) << name;
    EXPECT_GE(far, 1500.0) << name;
  }
}

}  // namespace
}  // namespace tamar::scenes
