// Issue 16's realism, measured: the water mirrors the world, the sensor's noise and blur follow
// their model, labels agree with depth, and every built-in route is corner-rich across the frame.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "tamar/scenes/camera_sensor.hpp"
#include "tamar/scenes/estuary.hpp"
#include "tamar/scenes/renderer.hpp"
#include "tamar/scenes/scene_options.hpp"
#include "tamar/sim/scenario.hpp"
#include "tamar/sim/wave_field.hpp"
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

/// Image column of the world point (x, y, 0) seen by camera T.
double at_u(const PinholeRadtan& cam, const Eigen::Isometry3d& T, double x, double y) {
  return (*cam.project((T.inverse() * Eigen::Vector3d(x, y, 0)).eval())).x();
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

TEST(Realism, CalmWaterMirrorsTheShadingOfLitFaces) {
  // A lit (diffuse) box 40 m north, turned 45 degrees: the camera sees its south-west face, lit
  // by the default sun (azimuth 210, elevation 32), and its south-east face, lit at a grazing
  // angle. A planar mirror keeps their radiance, times the water's Fresnel reflectance F (the
  // same for both at the same incidence), so the contrast of the two faces in the mirror is
  // 0.9 F (the renderer's reflectance of the mirror term) times their contrast seen directly.
  Estuary e;
  e.route_m = {{-10, 0}, {10, 0}};
  e.options.haze_visibility_m = 0.0;
  e.meshes.push_back(makeBox({0, 40, 3}, {6, 6, 6}, std::numbers::pi / 4, Material::kCabin, 400.0));
  const Eigen::Isometry3d T = northCamera(1.5);
  const PinholeRadtan cam = flea3Default();
  EstuaryRenderer renderer(e, cam);
  const RenderedFrame f = renderer.render(T, 0.0);
  auto at = [&](const Eigen::Vector3d& p) { return (*cam.project((T.inverse() * p).eval())); };
  auto grey = [&](const Eigen::Vector2d& p) {
    return cv::mean(f.grey(cv::Rect(static_cast<int>(p.x()) - 3, static_cast<int>(p.y()) - 3, 7, 7)))[0];
  };
  // Face centres (the box's corners toward the camera at (0, 40 - 4.24)), at heights 3 and -3.
  const double r = 3.0 * std::sqrt(2.0);
  const Eigen::Vector3d sw(-r / 2, 40 - r / 2, 3), se(r / 2, 40 - r / 2, 3);
  const Eigen::Vector3d sw_m(sw.x(), sw.y(), -3), se_m(se.x(), se.y(), -3);
  const double d_sw = grey(at(sw)), d_se = grey(at(se)), m_sw = grey(at(sw_m)), m_se = grey(at(se_m));
  ASSERT_EQ(f.labels.at<std::uint8_t>(static_cast<int>(at(sw_m).y()), static_cast<int>(at(sw_m).x())), kLabelWater);
  ASSERT_GT(d_sw, d_se + 30.0) << "the sun lights the south-west face more";
  // Schlick at the reflection point of the faces' mirror middles.
  const Eigen::Vector3d view = (sw_m - T.translation()).normalized();
  const double F = 0.02 + 0.98 * std::pow(1.0 - std::abs(view.z()), 5.0);
  const double ratio = (m_sw - m_se) / (d_sw - d_se);
  EXPECT_NEAR(ratio, 0.9 * F, 0.25 * 0.9 * F) << "direct " << d_sw << " / " << d_se << ", mirror " << m_sw << " / " << m_se
                                              << ", F " << F;
}

TEST(Realism, ReflectionTouchesWhatStandsInTheWater) {
  // A black box standing in the water 120 m north, the camera 0.6 m up (the routes' camera
  // height): its mirror image starts at its waterline, 3 px below the horizon, which the
  // half-resolution mirror pass cannot place to a pixel. The water rows just under the
  // waterline must read the box's dark mirror image, not the bright sky reflection beside it —
  // on flat water and on calm water with ripples (Hs 2 cm), whose tilted facets near the box
  // see the box itself, at most its foot.
  Estuary e;
  e.route_m = {{-10, 0}, {10, 0}};
  e.options.haze_visibility_m = 0.0;
  e.meshes.push_back(makeBox({0, 120, 3}, {60, 4, 6}, 0.0, Material::kTestBlack));
  const Eigen::Isometry3d T = northCamera(0.6);
  const PinholeRadtan cam = flea3Default();
  sim::WaveOptions calm;
  calm.significant_height_m = 0.02;
  const sim::WaveField ripples(calm, 5);
  for (const bool waves : {false, true}) {
    EstuaryRenderer renderer(e, cam, waves ? surfaceOf(ripples) : SurfaceSampler{});
    for (const double t_s : {0.0, 1.3, 2.9}) {
      const RenderedFrame f = renderer.render(T, t_s);
      // Columns across the box's middle 40 m; the waterline from the labels.
      const int u0 = static_cast<int>(at_u(cam, T, -20.0, 120.0)), u1 = static_cast<int>(at_u(cam, T, 20.0, 120.0));
      double near_sum = 0.0, deep_sum = 0.0;
      int n = 0;
      for (int u = u0; u <= u1; ++u) {
        int w = -1;
        for (int v = 1; v < f.labels.rows && w < 0; ++v)
          if (f.labels.at<std::uint8_t>(v, u) == kLabelWater && f.labels.at<std::uint8_t>(v - 1, u) == kLabelStructure) w = v;
        ASSERT_GT(w, 0) << "column " << u;
        near_sum += 0.5 * (f.grey.at<std::uint8_t>(w, u) + f.grey.at<std::uint8_t>(w + 1, u));
        deep_sum += 0.2 * (f.grey.at<std::uint8_t>(w + 4, u) + f.grey.at<std::uint8_t>(w + 5, u) + f.grey.at<std::uint8_t>(w + 6, u) +
                           f.grey.at<std::uint8_t>(w + 7, u) + f.grey.at<std::uint8_t>(w + 8, u));
        ++n;
      }
      const double near = near_sum / n, deep = deep_sum / n;
      // The sky reflection beside the box, at the same rows.
      const int w_mid = static_cast<int>(std::lround((*cam.project((T.inverse() * Eigen::Vector3d(0, 120, 0)).eval())).y()));
      const int u_side = static_cast<int>(at_u(cam, T, 45.0, 120.0));
      const double beside = cv::mean(f.grey(cv::Rect(u_side - 3, w_mid, 7, 6)))[0];
      EXPECT_GT(beside, deep + 40.0) << "waves " << waves << " t " << t_s;
      EXPECT_LT(std::abs(near - deep), 0.2 * (beside - deep))
          << "waves " << waves << " t " << t_s << ": under the waterline " << near << ", deeper " << deep << ", sky " << beside;
    }
  }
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

TEST(Realism, EveryBuiltInRouteIsCornerRichAcrossTheFrameAndSeesTheUplands) {
  // Issue 16's check on seeds no other test uses: the uplands 3-5 km away stand above the valley
  // rims in elevation angle by construction (SceneOptions: the plateau rises faster than the
  // distance), not for one seed, so the farthest visible point is beyond 1.5 km on every route.
  const std::filesystem::path dir = tamar::test::sourceDir() / "scenes/scenarios";
  for (const char* name :
       {"halton_quay", "halton_quay_still", "calstock", "cotehele", "bohetherick"}) {
    const sim::Scenario sc = sim::loadScenario(dir / (std::string(name) + ".yaml"));
    const SceneOptions opt = loadSceneOptions(sc.scene, sc.source);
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
    for (const std::uint64_t seed : {11u, 12u, 13u}) {
      const Estuary e = EstuaryGenerator(opt).generate(sc.route.waypoints_enu_m, seed);
      EstuaryRenderer r(e, sc.camera.intrinsics);
      r.setSensor(sc.camera.sensor, sc.camera.exposure_s, seed);
      const RenderedFrame f = r.render(T, 30.0);
      std::vector<cv::Point2f> corners;
      cv::goodFeaturesToTrack(f.grey, corners, 1000, 0.01, 8.0);
      bool cols[8] = {}, rows[6] = {};
      for (const auto& c : corners)
        cols[static_cast<int>(c.x * 8 / 800)] = rows[static_cast<int>(c.y * 6 / 600)] = true;
      const int nc = static_cast<int>(std::count(cols, cols + 8, true)),
                nr = static_cast<int>(std::count(rows, rows + 6, true));
      double far = 0.0;
      cv::Mat finite = f.depth_m < std::numeric_limits<float>::infinity();
      cv::minMaxLoc(f.depth_m, nullptr, &far, nullptr, nullptr, finite);
      // Image columns that show ground beyond 1.5 km (over the rims and between the trees).
      int far_columns = 0;
      const cv::Mat beyond = (f.depth_m >= 1500.0) & finite;
      for (int u = 0; u < beyond.cols; ++u) far_columns += cv::countNonZero(beyond.col(u)) > 0;
      std::printf(
          "%s seed %d: %zu corners, spread %d/8 columns x %d/6 rows, farthest %.0f m, %d%% of "
          "columns beyond 1.5 km\n",
          name, static_cast<int>(seed), corners.size(), nc, nr, far,
          100 * far_columns / beyond.cols);
      EXPECT_GE(corners.size(), 300u) << name << " seed " << seed;
      EXPECT_EQ(nc, 8) << name << " seed " << seed;
      EXPECT_GE(nr, 3) << name << " seed " << seed;
      EXPECT_GE(far, 1500.0) << name << " seed " << seed;
    }
  }
}

}  // namespace
}  // namespace tamar::scenes
