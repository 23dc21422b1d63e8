// The procedural estuary (no rendering): options, YAML, determinism, seeds, extremes.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tamar/scenes/estuary.hpp"
#include "tamar/scenes/scene_options.hpp"
#include "tamar/scenes/textures.hpp"

namespace tamar::scenes {
namespace {

double meanBankOffset(const Waterline& a, const Waterline& b) {
  double s = 0;
  const std::size_t n = std::min(a.points_m.size(), b.points_m.size());
  for (std::size_t i = 0; i < n; ++i) s += (a.points_m[i] - b.points_m[i]).norm();
  return s / static_cast<double>(n);
}

TEST(Estuary, SameSeedSameMeshesTwoSeedsDifferentShorelines) {
  const auto route = defaultRoute();
  const EstuaryGenerator g(SceneOptions{});
  const Estuary a = g.generate(route, 1), a2 = g.generate(route, 1), b = g.generate(route, 2);
  ASSERT_EQ(a.meshes.size(), a2.meshes.size());
  for (std::size_t i = 0; i < a.meshes.size(); ++i) {
    ASSERT_EQ(a.meshes[i].vertices_m.size(), a2.meshes[i].vertices_m.size());
    for (std::size_t k = 0; k < a.meshes[i].vertices_m.size(); ++k)
      ASSERT_EQ(a.meshes[i].vertices_m[k], a2.meshes[i].vertices_m[k]);
  }
  EXPECT_EQ(meanBankOffset(a.port_waterline, a2.port_waterline), 0.0);
  // Two seeds: the port waterline differs by tens of metres on average (banks in 25..150 m).
  EXPECT_GT(meanBankOffset(a.port_waterline, b.port_waterline), 10.0);
  EXPECT_NE(a.triangleCount(), b.triangleCount());
}

TEST(Estuary, BanksStayWithinTheirRangesAndTheChannelWidthIsSensible) {
  const auto route = defaultRoute();
  SceneOptions o;
  const Estuary e = EstuaryGenerator(o).generate(route, 9);
  ASSERT_EQ(e.port_waterline.points_m.size(), e.starboard_waterline.points_m.size());
  double wmin = 1e9, wmax = 0;
  for (std::size_t i = 0; i < e.port_waterline.points_m.size(); ++i) {
    const double w = (e.port_waterline.points_m[i] - e.starboard_waterline.points_m[i]).norm();
    wmin = std::min(wmin, w);
    wmax = std::max(wmax, w);
  }
  EXPECT_GE(wmin, 50.0 - 1e-6);
  EXPECT_LE(wmax, 300.0 + 1e-6);
  EXPECT_GT(wmax - wmin, 40.0) << "banks should bend";
  // Every kind of thing is there.
  bool has[kMaterialCount] = {};
  for (const auto& m : e.meshes) has[static_cast<int>(m.material)] = true;
  for (Material m : {Material::kMud, Material::kMeadow, Material::kFoliage, Material::kBark, Material::kStone,
                     Material::kBrick, Material::kRoof, Material::kHull, Material::kReeds, Material::kHills})
    EXPECT_TRUE(has[static_cast<int>(m)]) << toString(m);
  // Ridges between 1 and 5 km from the route reach well above the banks.
  float top = 0;
  for (const auto& m : e.meshes)
    if (m.material == Material::kHills) top = std::max(top, m.bounds().max().z());
  EXPECT_GT(top, 100.0f);
}

TEST(Estuary, TheUplandsStandAboveTheRimsInElevationAngle) {
  // From the middle of the route (heading east, port is north), 1.4 m above the water: in 2-degree
  // sectors across the camera's 62-degree field to port, the steepest ground (mud, meadow, hills;
  // no trees or buildings) beyond 2 km rises above the steepest ground within 1.5 km in most
  // sectors, for every seed: the plateau rises faster than the distance (SceneOptions).
  const auto route = defaultRoute();
  const Eigen::Vector3d cam(400.0, 40.0, 1.4);
  for (const std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    const Estuary e = EstuaryGenerator(SceneOptions{}).generate(route, seed);
    constexpr int kSectors = 31;
    std::vector<double> near(kSectors, -1.0), far(kSectors, -1.0);
    for (const Mesh& m : e.meshes) {
      if (m.detail || !(m.material == Material::kMud || m.material == Material::kMeadow ||
                        m.material == Material::kHills))
        continue;
      for (const Eigen::Vector3f& v : m.vertices_m) {
        const Eigen::Vector3d q = v.cast<double>() - cam;
        const double r = std::hypot(q.x(), q.y());
        const double az_deg =
            std::atan2(q.x(), q.y()) * 180.0 / std::numbers::pi;  // from north, clockwise
        const int k = static_cast<int>(std::floor((az_deg + 31.0) / 2.0));
        if (k < 0 || k >= kSectors || r < 5.0) continue;
        const double angle = std::atan2(q.z(), r);
        if (r < 1500.0) near[k] = std::max(near[k], angle);
        if (r >= 2000.0) far[k] = std::max(far[k], angle);
      }
    }
    int above = 0;
    for (int k = 0; k < kSectors; ++k) above += far[k] > near[k];
    std::printf("seed %d: the uplands above the rims in %d of %d sectors\n", static_cast<int>(seed),
                above, kSectors);
    EXPECT_GE(above, 2 * kSectors / 3) << "seed " << seed;
  }
}

TEST(Estuary, GeneratorRejectsBadRoutes) {
  const EstuaryGenerator g(SceneOptions{});
  EXPECT_THROW(g.generate({}, 1), std::invalid_argument);
  EXPECT_THROW(g.generate({{0, 0}}, 1), std::invalid_argument);
  EXPECT_THROW(g.generate({{0, 0}, {0, 0}}, 1), std::invalid_argument);
  EXPECT_THROW(g.generate({{0, 0}, {std::nan(""), 1}}, 1), std::invalid_argument);
}

TEST(SceneOptions, ValidateNamesTheField) {
  SceneOptions o;
  EXPECT_NO_THROW(o.validate());
  o.port_bank_max_m = 1.0;
  try {
    o.validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("port_bank_max_m"), std::string::npos) << e.what();
  }
  o = SceneOptions{};
  o.cloud_cover = 2.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = SceneOptions{};
  // The plateau would rise slower than the distance: the rims would hide the uplands.
  o.upland_exponent = 0.8;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = SceneOptions{};
  o.upland_distance_m = o.hill_distance_max_m + 1.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(SceneOptions, YamlLoadsKnownKeysAndRejectsUnknownOnes) {
  const YAML::Node ok = YAML::Load("port_bank_min_m: 4\nport_bank_max_m: 8\ndepth_mode: standard\n");
  const SceneOptions o = loadSceneOptions(ok, "scenario.yaml");
  EXPECT_EQ(o.port_bank_min_m, 4.0);
  EXPECT_EQ(o.port_bank_max_m, 8.0);
  EXPECT_EQ(o.depth_mode, DepthMode::kStandard);
  EXPECT_EQ(loadSceneOptions(YAML::Node(), "x.yaml").trees_per_km, SceneOptions{}.trees_per_km);

  auto message = [](const std::string& text) {
    try {
      loadSceneOptions(YAML::Load(text), "scen.yaml");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string unknown = message("cloud_cover: 0.2\nbogus_key: 3\n");
  EXPECT_NE(unknown.find("scen.yaml:2"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("bogus_key"), std::string::npos) << unknown;
  const std::string near = message("cloud_cover: 0.2\nclould_cover: 3\n");
  EXPECT_NE(near.find("did you mean 'scene.cloud_cover'"), std::string::npos) << near;
  const std::string type = message("cloud_cover: lots\n");
  EXPECT_NE(type.find("cloud_cover"), std::string::npos) << type;
  EXPECT_NE(type.find("wrong type"), std::string::npos) << type;
  const std::string invalid = message("sun_elevation_deg: -5\n");
  EXPECT_NE(invalid.find("sun_elevation_deg"), std::string::npos) << invalid;
  EXPECT_NE(message("depth_mode: reversed\n").find("depth_mode"), std::string::npos);
  EXPECT_NE(message("[1, 2]\n").find("mapping"), std::string::npos);
}

TEST(Textures, DeterministicPerSeedAndCornerRich) {
  const cv::Mat a = makeTexture(Material::kBrick, 4), b = makeTexture(Material::kBrick, 4), c = makeTexture(Material::kBrick, 5);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 0.0);
  const cv::Mat sky = makeSkyPanorama(SceneOptions{}, 4);
  EXPECT_EQ(sky.cols, 2 * sky.rows);
  // The sky lookup used for reflections matches the panorama (straight up = top row).
  const Eigen::Vector2d up = skyDirectionToPixel({0, 0, 1}, sky.cols, sky.rows);
  EXPECT_NEAR(up.y(), -0.5, 1e-9);
  const Eigen::Vector2d north = skyDirectionToPixel({0, 1, 0}, sky.cols, sky.rows);
  EXPECT_NEAR(north.x(), sky.cols / 2.0 - 0.5, 1e-9);
  EXPECT_NEAR(north.y(), sky.rows / 2.0 - 0.5, 1e-9);
}

}  // namespace
}  // namespace tamar::scenes
