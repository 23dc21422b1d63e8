// The estuary renderer: headless, not blank, corner-rich, metric depth, projection consistency,
// determinism, seeds, extremes, water from the surface function. Each test renders a handful of
// frames (a renderer costs ~1 s to set up on llvmpipe).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "tamar/scenes/estuary.hpp"
#include "tamar/scenes/renderer.hpp"

namespace tamar::scenes {
namespace {

/// Camera at route waypoint i, `height_m` above mean water, looking to port (left of travel),
/// level: cam z to port, x forward (right in the image), y down.
Eigen::Isometry3d portCamera(const std::vector<Eigen::Vector2d>& route, std::size_t i, double height_m = 1.2) {
  const Eigen::Vector2d t = (route[i + 1] - route[i]).normalized();
  Eigen::Matrix3d R;
  R.col(2) = Eigen::Vector3d(-t.y(), t.x(), 0.0);
  R.col(0) = Eigen::Vector3d(t.x(), t.y(), 0.0);
  R.col(1) = R.col(2).cross(R.col(0));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(route[i].x(), route[i].y(), height_m);
  return T;
}

/// One travelling sine wave of amplitude a_m (heights and slopes; no displacement).
SurfaceSampler swell(double a_m) {
  return [a_m](double x, double y, double t) {
    const double ph = 0.5 * x + 0.3 * y - 1.7 * t;
    sim::WaveSample s{};
    s.height_m = a_m * std::sin(ph);
    s.slope = Eigen::Vector2d(0.5 * a_m * std::cos(ph), 0.3 * a_m * std::cos(ph));
    s.displacement_m = Eigen::Vector2d::Zero();
    s.velocity_mps = Eigen::Vector3d::Zero();
    return s;
  };
}

/// A camera at (0, 0, h) looking north (world +y), level.
Eigen::Isometry3d northCamera(double h) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = Eigen::Vector3d(1, 0, 0);   // image right = east
  T.linear().col(1) = Eigen::Vector3d(0, 0, -1);  // image down = down
  T.linear().col(2) = Eigen::Vector3d(0, 1, 0);   // optical axis = north
  T.translation() = Eigen::Vector3d(0, 0, h);
  return T;
}

/// A square facing the camera (normal toward -cam z), centred on p_cam (cam frame), side `side`.
Mesh facingSquare(const Eigen::Isometry3d& T_world_cam, const Eigen::Vector3d& p_cam, double side, Material m) {
  const double h = side / 2;
  std::array<Eigen::Vector3d, 4> c;
  const Eigen::Vector3d off[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  for (int i = 0; i < 4; ++i) c[i] = T_world_cam * (p_cam + off[i]);
  return makeQuad(c, m);
}

/// An estuary holding only the given meshes (test targets), along a token route.
Estuary targetsOnly(std::vector<Mesh> meshes, DepthMode mode = DepthMode::kLogarithmic) {
  Estuary e;
  e.route_m = {{-10, 0}, {10, 0}};
  e.options.depth_mode = mode;
  e.options.haze_visibility_m = 0.0;
  e.meshes = std::move(meshes);
  return e;
}

TEST(Render, DefaultShorelineRendersHeadlessAndIsRich) {
  unsetenv("DISPLAY");
  unsetenv("WAYLAND_DISPLAY");
  const auto route = defaultRoute();
  const Estuary e = EstuaryGenerator(SceneOptions{}).generate(route, 7);
  EstuaryRenderer r(e, flea3Default());
  const auto f = r.render(portCamera(route, 8), 0.0);
  ASSERT_EQ(f.bgr.size(), cv::Size(800, 600));
  ASSERT_EQ(f.bgr.type(), CV_8UC3);
  ASSERT_EQ(f.grey.type(), CV_8UC1);
  ASSERT_EQ(f.depth_m.type(), CV_32F);
  cv::Scalar mean, sd;
  cv::meanStdDev(f.grey, mean, sd);
  EXPECT_GT(sd[0], 20.0) << "image nearly uniform";
  // Colour histogram: hue spread over several bins (sky blue, greens, browns, brick).
  cv::Mat hsv;
  cv::cvtColor(f.bgr, hsv, cv::COLOR_BGR2HSV);
  int bins[12] = {};
  for (int y = 0; y < hsv.rows; ++y)
    for (int x = 0; x < hsv.cols; ++x) {
      const auto v = hsv.at<cv::Vec3b>(y, x);
      if (v[1] > 40 && v[2] > 30) ++bins[v[0] * 12 / 180];
    }
  int populated = 0;
  for (int b : bins) populated += b > 2000 ? 1 : 0;
  EXPECT_GE(populated, 3) << "too few colours";
  const int corners = countCorners(f.grey);
  EXPECT_GE(corners, 250) << "a default shoreline view should carry a few hundred corners";
  // Depth: water right below the camera a few metres away, sky at infinity, banks in between.
  double mn, mx;
  const cv::Mat finite = f.depth_m < std::numeric_limits<float>::infinity();
  cv::minMaxLoc(f.depth_m, &mn, &mx, nullptr, nullptr, finite);
  EXPECT_GT(mn, 1.0);
  EXPECT_LT(mn, 6.0);
  EXPECT_GT(mx, 100.0);
  EXPECT_TRUE(std::isinf(f.depth_m.at<float>(0, 400))) << "top of the image should be sky";
}

TEST(Render, KnownObjectsReadBackAtTheirDepth) {
  const PinholeRadtan cam = flea3Default();
  const Eigen::Isometry3d T = northCamera(100.0);
  struct Target {
    double z_m;
    double u_px;
  };
  const Target targets[] = {{5.0, 200.0}, {500.0, 400.0}, {4000.0, 600.0}};
  for (const DepthMode mode : {DepthMode::kLogarithmic, DepthMode::kLogarithmicFragment, DepthMode::kStandard}) {
    std::vector<Mesh> meshes;
    for (const auto& t : targets) {
      const Eigen::Vector3d m = cam.unproject({t.u_px, 300.0});
      meshes.push_back(facingSquare(T, m * t.z_m, 40.0 * t.z_m / cam.fx_px, Material::kTestWhite));
    }
    EstuaryRenderer r(targetsOnly(meshes, mode), cam);
    const auto f = r.render(T, 0.0);
    for (const auto& t : targets) {
      double worst = 0.0;
      for (int dv = -3; dv <= 3; ++dv)
        for (int du = -3; du <= 3; ++du) {
          const float d = f.depth_m.at<float>(300 + dv, static_cast<int>(t.u_px) + du);
          worst = std::max(worst, std::abs(d - t.z_m) / t.z_m);
          EXPECT_EQ(f.grey.at<std::uint8_t>(300 + dv, static_cast<int>(t.u_px) + du), 255);
        }
      std::printf("%s depth at %6.0f m: worst relative error %.2e\n", toString(mode).c_str(), t.z_m, worst);
      // Stated accuracy: logarithmic depth (either) 1e-5 (measured ~1e-6); OpenGL's standard 1e-2.
      EXPECT_LT(worst, mode == DepthMode::kStandard ? 1e-2 : 1e-5) << toString(mode) << " at " << t.z_m << " m";
    }
  }
}

// The default logarithmic depth is written per vertex on the detail meshes (trees, reeds, boats)
// and per fragment elsewhere: on a whole frame of the default estuary it stays within its stated
// bound of the exact per-fragment depth everywhere, and the two draw the same picture but at a
// few edges.
TEST(Render, PerVertexLogDepthStaysCloseToTheExactDepth) {
  const auto route = defaultRoute();
  SceneOptions o;
  o.depth_mode = DepthMode::kLogarithmic;
  const Estuary a = EstuaryGenerator(o).generate(route, 11);
  o.depth_mode = DepthMode::kLogarithmicFragment;
  const Estuary b = EstuaryGenerator(o).generate(route, 11);
  EstuaryRenderer ra(a, flea3Default()), rb(b, flea3Default());
  const auto fa = ra.render(portCamera(route, 6), 0.0), fb = rb.render(portCamera(route, 6), 0.0);
  std::vector<double> rel, rel_near;  // rel_near: within 300 m, where only detail meshes are per vertex
  int sky_differs = 0, exact = 0;
  for (int v = 0; v < fa.depth_m.rows; ++v)
    for (int u = 0; u < fa.depth_m.cols; ++u) {
      const float za = fa.depth_m.at<float>(v, u), zb = fb.depth_m.at<float>(v, u);
      if (std::isinf(za) != std::isinf(zb)) ++sky_differs;
      else if (std::isfinite(za)) {
        rel.push_back(std::abs(za - zb) / zb);
        if (zb < 300.0f) rel_near.push_back(rel.back());
        exact += za == zb;
      }
    }
  ASSERT_GT(rel.size(), 100000u);
  ASSERT_GT(rel_near.size(), 50000u);
  std::sort(rel.begin(), rel.end());
  const double p99 = rel[rel.size() * 99 / 100];
  const double near_max = *std::max_element(rel_near.begin(), rel_near.end());
  cv::Mat diff;
  cv::absdiff(fa.grey, fb.grey, diff);
  const int grey_differs = cv::countNonZero(diff > 8);
  std::printf("per-vertex (detail meshes, far strip) vs per-fragment log depth: %.1f %% of pixels identical, p99 %.1e, "
              "max %.1e relative (within 300 m: max %.1e); %d sky pixels and %d grey pixels (> 8 levels) differ of %d\n",
              100.0 * exact / static_cast<double>(rel.size()), p99, rel.back(), near_max, sky_differs, grey_differs,
              fa.grey.rows * fa.grey.cols);
  EXPECT_GT(exact, static_cast<int>(rel.size() / 2)) << "terrain and water keep the exact depth";
  // The far strip's triangles span at most ~1.35x in distance: ln(1.35)^2 / 8 = 1.1 % of z.
  EXPECT_LT(p99, 5e-3);
  EXPECT_LT(rel.back(), 1.5e-2);
  EXPECT_LT(near_max, 3e-3) << "the detail meshes' small triangles";
  EXPECT_LT(sky_differs, 200);
  EXPECT_LT(grey_differs, fa.grey.rows * fa.grey.cols / 1000);
}

TEST(Render, SurfacesOneMetreApartAtThreeKilometresDoNotZFight) {
  const PinholeRadtan cam = flea3Default();
  const Eigen::Isometry3d T = northCamera(400.0);
  // High above the water, so that no ray to the squares meets the water first.
  const Eigen::Vector3d axis(0, 0, 1);
  // The front square (3000 m) covers the centre; the back one (3001 m) is larger. Both orders of
  // drawing are tried, since z-fighting depends on which is drawn last.
  for (int order = 0; order < 2; ++order) {
    Mesh front = facingSquare(T, axis * 3000.0, 60.0 * 3000.0 / cam.fx_px, Material::kTestWhite);
    Mesh back = facingSquare(T, axis * 3001.0, 120.0 * 3001.0 / cam.fx_px, Material::kTestBlack);
    std::vector<Mesh> meshes = order == 0 ? std::vector<Mesh>{front, back} : std::vector<Mesh>{back, front};
    EstuaryRenderer r(targetsOnly(meshes), cam);
    const auto f = r.render(T, 0.0);
    const Eigen::Vector2d c = *cam.project(axis);
    int wrong = 0, n = 0;
    for (int dv = -25; dv <= 25; ++dv)
      for (int du = -25; du <= 25; ++du) {
        const int u = static_cast<int>(std::lround(c.x())) + du, v = static_cast<int>(std::lround(c.y())) + dv;
        ++n;
        const float d = f.depth_m.at<float>(v, u);
        if (!(std::abs(d - 3000.0f) < 0.25f) || f.grey.at<std::uint8_t>(v, u) != 255) {
          ++wrong;
        }
      }
    EXPECT_EQ(wrong, 0) << "of " << n << " pixels of the front surface (draw order " << order << ")";
    // Beside the front square, the back one reads 3001 m.
    const float d_back = f.depth_m.at<float>(static_cast<int>(c.y()), static_cast<int>(c.x()) + 50);
    EXPECT_NEAR(d_back, 3001.0f, 0.25f);
  }
}

TEST(Render, ProjectedScenePointsLandOnTheirPixels) {
  // Checkerboard squares (2 x 2 cells) at 9 places over the image, including the corners where
  // the distortion is strongest. The X-junction at each square's centre, found to sub-pixel
  // precision by cv::cornerSubPix, must be where PinholeRadtan::project puts that scene point.
  for (const bool distorted : {true, false}) {
    PinholeRadtan cam = flea3Default();
    if (!distorted) cam.k1 = cam.k2 = cam.p1 = cam.p2 = 0.0;
    const Eigen::Isometry3d T = northCamera(100.0);
    std::vector<Mesh> meshes;
    std::vector<Eigen::Vector3d> centres;
    for (double u : {40.0, 400.0, 760.0})
      for (double v : {40.0, 300.0, 560.0}) {
        const Eigen::Vector3d p = cam.unproject({u + 0.37, v - 0.21}) * 50.0;  // off the pixel grid on purpose
        centres.push_back(p);
        meshes.push_back(facingSquare(T, p, 36.0 * 50.0 / cam.fx_px, Material::kTestChecker));
      }
    EstuaryRenderer r(targetsOnly(meshes), cam);
    const auto f = r.render(T, 0.0);
    double worst = 0.0;
    for (const auto& p : centres) {
      const Eigen::Vector2d px = *cam.project(p);
      std::vector<cv::Point2f> corner{cv::Point2f(static_cast<float>(std::round(px.x())), static_cast<float>(std::round(px.y())))};
      cv::cornerSubPix(f.grey, corner, cv::Size(6, 6), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
      const Eigen::Vector2d err(corner[0].x - px.x(), corner[0].y - px.y());
      std::printf("  at (%6.2f, %6.2f): found - projected = (%+.3f, %+.3f) px\n", px.x(), px.y(), err.x(), err.y());
      worst = std::max(worst, err.norm());
    }
    std::printf("projection consistency (%s): worst %.3f px\n", distorted ? "distorted" : "pinhole", worst);
    EXPECT_LT(worst, 0.15) << (distorted ? "with distortion" : "pinhole");
  }
}

TEST(Render, SameSeedAndPoseGiveIdenticalPixels) {
  const auto route = defaultRoute();
  const Estuary a = EstuaryGenerator(SceneOptions{}).generate(route, 3);
  const Estuary b = EstuaryGenerator(SceneOptions{}).generate(route, 3);
  ASSERT_EQ(a.triangleCount(), b.triangleCount());
  const SurfaceSampler wave = swell(0.2);
  EstuaryRenderer ra(a, flea3Default(), wave);
  EstuaryRenderer rb(b, flea3Default(), wave);
  const auto fa = ra.render(portCamera(route, 5), 2.5);
  const auto fb = rb.render(portCamera(route, 5), 2.5);
  const auto fa2 = ra.render(portCamera(route, 5), 2.5);
  EXPECT_EQ(cv::norm(fa.bgr, fb.bgr, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fa.bgr, fa2.bgr, cv::NORM_INF), 0.0);
  const cv::Mat fin = fa.depth_m < std::numeric_limits<float>::infinity();
  EXPECT_EQ(cv::norm(fa.depth_m, fb.depth_m, cv::NORM_INF, fin), 0.0);
}

// The sky panorama wraps around in azimuth without a seam: at every heading the sky above the
// horizon has no column that stands out from its neighbours (a mipmapped lookup drew a blue line
// where VTK's sphere projection wraps its texture coordinate).
TEST(Render, TheSkyHasNoSeamAtAnyHeading) {
  Mesh marker = makeQuad({Eigen::Vector3d(1e4, 1e4, -50), Eigen::Vector3d(1e4 + 1, 1e4, -50),
                          Eigen::Vector3d(1e4 + 1, 1e4 + 1, -50), Eigen::Vector3d(1e4, 1e4 + 1, -50)},
                         Material::kTestWhite);  // out of view: the scene is the sky and the water
  Estuary e = targetsOnly({marker});
  e.seed = 101;  // a panorama with clouds where the wrap falls (mipmapped, the line read 8 levels)
  EstuaryRenderer r(e, flea3Default());
  double worst = 0.0;
  for (int k = 0; k < 36; ++k) {
    Eigen::Isometry3d T = northCamera(2.0);
    T.linear() = Eigen::AngleAxisd(k * std::numbers::pi / 18.0, Eigen::Vector3d::UnitZ()) * T.linear();
    const auto f = r.render(T, 0.0);
    cv::Mat band;
    f.grey(cv::Rect(0, 20, f.grey.cols, 200)).convertTo(band, CV_64F);
    cv::Mat col_mean;
    cv::reduce(band, col_mean, 0, cv::REDUCE_AVG);
    for (int u = 1; u + 1 < col_mean.cols; ++u)
      worst = std::max(worst, std::abs(col_mean.at<double>(0, u - 1) - 2.0 * col_mean.at<double>(0, u) +
                                       col_mean.at<double>(0, u + 1)));

  }
  std::printf("sky: largest second difference of a column's mean grey over 36 headings: %.2f levels\n", worst);
  EXPECT_LT(worst, 2.0);
}

TEST(Render, WaterMovesWithTheWavesAndTheSkyDoesNot) {
  const auto route = defaultRoute();
  SceneOptions o;
  o.port_bank_min_m = 1100;  // open water: the lower image is all water
  o.port_bank_max_m = 1400;
  const Estuary e = EstuaryGenerator(o).generate(route, 5);
  auto wave = [](double x, double y, double t) {
    const double k = 0.45, w = std::sqrt(9.81 * k), a = 0.15, ph = k * (0.8 * x + 0.6 * y) - w * t;
    sim::WaveSample s{};
    s.height_m = a * std::cos(ph);
    s.slope = -a * k * std::sin(ph) * Eigen::Vector2d(0.8, 0.6);
    s.displacement_m = Eigen::Vector2d::Zero();
    s.velocity_mps = Eigen::Vector3d::Zero();
    return s;
  };
  EstuaryRenderer r(e, flea3Default(), wave);
  const auto f0 = r.render(portCamera(route, 8), 0.0);
  const auto f1 = r.render(portCamera(route, 8), 0.7);
  const cv::Rect water(100, 420, 600, 150), sky(100, 20, 600, 100);
  EXPECT_GT(cv::norm(f0.grey(water), f1.grey(water), cv::NORM_L1) / water.area(), 1.0) << "water did not change";
  EXPECT_EQ(cv::norm(f0.grey(sky), f1.grey(sky), cv::NORM_INF), 0.0) << "sky changed";
  // The water is no longer uniform: waves shade it (reflection, glint).
  cv::Scalar m, sd;
  cv::meanStdDev(f0.grey(water), m, sd);
  EXPECT_GT(sd[0], 2.0);
}

TEST(Render, TheExtremes) {
  const auto route = defaultRoute();
  const Eigen::Isometry3d T = portCamera(route, 8);
  {  // only features beyond a kilometre: nothing above the horizon nearer than 1 km
    SceneOptions o;
    o.port_bank_min_m = 1100;
    o.port_bank_max_m = 1400;
    EstuaryRenderer r(EstuaryGenerator(o).generate(route, 11), flea3Default());
    const auto f = r.render(T, 0.0);
    const int horizon_row = static_cast<int>(flea3Default().cy_px);
    double mn, mx;
    const cv::Mat above = f.depth_m(cv::Rect(0, 0, 800, horizon_row - 2));
    const cv::Mat fin = above < std::numeric_limits<float>::infinity();
    ASSERT_GT(cv::countNonZero(fin), 800) << "no far shore visible";
    cv::minMaxLoc(above, &mn, &mx, nullptr, nullptr, fin);
    EXPECT_GT(mn, 1000.0);
  }
  {  // the bank a few metres away
    SceneOptions o;
    o.port_bank_min_m = 4;
    o.port_bank_max_m = 6;
    o.mud_flat_max_m = 1.5;
    EstuaryRenderer r(EstuaryGenerator(o).generate(route, 11), flea3Default());
    const auto f = r.render(T, 0.0);
    std::vector<float> d;
    for (int u = 0; u < 800; ++u) d.push_back(f.depth_m.at<float>(280, u));
    std::nth_element(d.begin(), d.begin() + 400, d.end());
    EXPECT_LT(d[400], 12.0) << "median depth just above the horizon";
    EXPECT_GT(countCorners(f.grey), 200);
  }
}

TEST(Render, MapViewShowsTheRoute) {
  const auto route = defaultRoute();
  const Estuary e = EstuaryGenerator(SceneOptions{}).generate(route, 7);
  const MapImage m = renderMap(e, 600, 150.0);
  ASSERT_EQ(m.bgr.cols, 600);
  EXPECT_NEAR(m.metres_per_px * m.bgr.cols, m.extent_m.sizes().x(), 1e-6);
  EXPECT_NEAR(m.metres_per_px * m.bgr.rows, m.extent_m.sizes().y(), 1e-6);
  // A waypoint in the middle of the route is drawn in the route colour where the extent says.
  const Eigen::Vector2d p = route[8];
  const int col = static_cast<int>(std::lround((p.x() - m.extent_m.min().x()) / m.metres_per_px - 0.5));
  const int row = static_cast<int>(std::lround((m.extent_m.max().y() - p.y()) / m.metres_per_px - 0.5));
  const cv::Vec3b c = m.bgr.at<cv::Vec3b>(row, col);
  EXPECT_GT(c[2], 200);
  EXPECT_GT(c[1], 150);
  EXPECT_LT(c[0], 80);
  // Land and water both present: the port waterline separates them.
  cv::Scalar mean, sd;
  cv::meanStdDev(m.bgr, mean, sd);
  EXPECT_GT(sd[1], 10.0);
}

TEST(Render, RejectsBadInput) {
  const Estuary e = targetsOnly({});
  PinholeRadtan bad = flea3Default();
  bad.fx_px = -1.0;
  EXPECT_THROW(EstuaryRenderer(e, bad), std::invalid_argument);
  EstuaryRenderer r(e, flea3Default());
  Eigen::Isometry3d T = northCamera(1.0);
  T.translation().x() = std::nan("");
  EXPECT_THROW(r.render(T, 0.0), std::invalid_argument);
  EXPECT_THROW(renderMap(e, 2), std::invalid_argument);
}

}  // namespace
}  // namespace tamar::scenes

namespace tamar::scenes {
namespace {

// Pipelined rendering (submit/take, what tamar run uses) gives the very frames of render(),
// in order, whether the caller draws (draw_threads 0) or two threads draw frames at once, each
// into its own copy of the scene; with waves, the mirror pass and the sensor (motion blur from
// the previous pose, auto exposure, noise), all of which could differ if frames went out of
// order or a scene carried anything from one frame to the next.
TEST(Render, PipelinedFramesAreThoseOfRenderInOrder) {
  SceneOptions o;
  o.reflections = true;
  const auto route = defaultRoute();
  const Estuary e = EstuaryGenerator(o).generate(route, 3);
  const SurfaceSampler wave = swell(0.15);
  // Six frames 0.05 s apart, the camera moving along the route and turning.
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k < 6; ++k) {
    Eigen::Isometry3d T = portCamera(route, 6);
    T.translation() += 0.6 * k * T.linear().col(0);
    T.linear() = T.linear() * Eigen::AngleAxisd(0.01 * k, Eigen::Vector3d::UnitY()).toRotationMatrix();
    poses.push_back(T);
  }
  auto serial = [&] {
    EstuaryRenderer r(e, flea3Default(), wave);
    r.setSensor(sim::CameraSensorOptions{}, 0.005, 7);
    std::vector<RenderedFrame> out;
    for (int k = 0; k < 6; ++k) out.push_back(r.render(poses[k], 0.05 * k));
    return out;
  }();
  for (int draw_threads : {0, 2}) {
    EstuaryRenderer r(e, flea3Default(), wave, draw_threads);
    r.setSensor(sim::CameraSensorOptions{}, 0.005, 7);
    EXPECT_THROW(r.take(), std::logic_error);
    std::vector<RenderedFrame> out;
    for (int k = 0; k < 6; ++k) {
      r.submit(poses[k], 0.05 * k);
      if (k == 3) {
        EXPECT_THROW(r.render(poses[k], 0.05 * k), std::logic_error);
      }
      if (r.inFlight() > 2) out.push_back(r.take());
    }
    while (r.inFlight() > 0) out.push_back(r.take());
    ASSERT_EQ(out.size(), 6u);
    for (int k = 0; k < 6; ++k) {
      SCOPED_TRACE("draw_threads " + std::to_string(draw_threads) + ", frame " + std::to_string(k));
      EXPECT_EQ(cv::norm(out[k].bgr, serial[k].bgr, cv::NORM_INF), 0.0);
      EXPECT_EQ(cv::norm(out[k].labels, serial[k].labels, cv::NORM_INF), 0.0);
      EXPECT_EQ(cv::norm(out[k].grey, serial[k].grey, cv::NORM_INF), 0.0);
      EXPECT_EQ(out[k].exposure.gain, serial[k].exposure.gain);
      EXPECT_EQ(out[k].exposure.blur_max_px, serial[k].exposure.blur_max_px);
    }
    EXPECT_GT(serial[5].exposure.blur_max_px, 0.3);  // the blur was on: order mattered
    Eigen::Isometry3d bad = poses[0];
    bad.translation().x() = std::nan("");
    EXPECT_THROW(r.submit(bad, 1.0), std::invalid_argument);
    // After all that, render() still works, and continues the same sequence's state.
    EXPECT_NO_THROW(r.render(poses[0], 2.0));
  }
}

}  // namespace
}  // namespace tamar::scenes
