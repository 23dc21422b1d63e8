// The procedural estuary as plain data: triangle meshes in world ENU (docs/conventions.md), each
// with one material. Built by EstuaryGenerator from a route and a seed; drawn by EstuaryRenderer.
// Nothing here knows about VTK or waves (the water surface is drawn from the wave field).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "tamar/scenes/scene_options.hpp"

namespace tamar::scenes {

/// Surface kinds; each has one procedural texture (textures.hpp).
enum class Material {
  kMud, kMeadow, kFoliage, kBark, kStone, kBrick, kRoof, kHull, kCabin, kReeds, kHills,
  kTestWhite,  ///< unlit white, for tests (projection and depth targets)
  kTestChecker, ///< unlit black/white checker, for tests
  kTestBlack,   ///< unlit black, for tests (backdrops)
  kConifer,     ///< dark blue-green needles (pines, firs)
  kFoliageLight ///< yellow-green leaves (birch, willow, ash)
};
constexpr int kMaterialCount = 16;
std::string toString(Material m);

struct Mesh {
  Material material = Material::kMud;
  std::vector<Eigen::Vector3f> vertices_m;  ///< world ENU
  std::vector<Eigen::Vector3f> normals;     ///< unit, one per vertex
  std::vector<Eigen::Vector2f> uv;          ///< texture coordinates (textures repeat), one per vertex
  std::vector<std::array<std::uint32_t, 3>> triangles;  ///< counter-clockwise seen from outside
  bool detail = false;  ///< level of detail: hidden when farther than SceneOptions::detail_range_m
  bool far_field = false;  ///< the far strip out to the ridges (>= ~100 m beyond the near bank)

  /// Appends another mesh of any material (its indices shifted).
  void append(const Mesh& other);
  Eigen::AlignedBox3f bounds() const;
};

/// One bank's waterline, sampled along the route (for the map view and for tests).
struct Waterline {
  std::vector<Eigen::Vector2d> points_m;  ///< world ENU (x, y), in route order
};

struct Estuary {
  std::vector<Eigen::Vector2d> route_m;  ///< the route it was built along (world ENU x, y)
  std::uint64_t seed = 0;
  SceneOptions options;
  std::vector<Mesh> meshes;  ///< merged per material and per tile of the route
  Waterline port_waterline, starboard_waterline;
  Eigen::AlignedBox2d extent_m;  ///< horizontal extent of all geometry

  std::size_t triangleCount() const;
};

/// Builds the seeded procedural estuary along a route. Deterministic: same route, options and seed
/// give identical meshes. The route needs >= 2 waypoints with >= 10 m between first and last.
class EstuaryGenerator {
 public:
  /// The longest channel (route plus both margins) it builds: memory and time grow linearly with
  /// it (about 12 MB and 0.1 s per km, docs/scenes.md), so a far waypoint is an error, not a hang.
  static constexpr double kMaxChannelLengthM = 120'000.0;
  explicit EstuaryGenerator(SceneOptions options);  ///< validates; throws std::invalid_argument
  /// Throws std::invalid_argument when the route is too short, not finite or longer than
  /// kMaxChannelLengthM with its margins.
  Estuary generate(const std::vector<Eigen::Vector2d>& route_m, std::uint64_t seed) const;

 private:
  SceneOptions options_;
};

/// A gentle 800 m reach with one bend, heading roughly east: the built-in default route used
/// until a scenario supplies one.
std::vector<Eigen::Vector2d> defaultRoute();

// Mesh builders (world ENU), used by the generator and by tests to place known objects.
/// Axis-aligned box (before yaw about z through its centre), flat normals, uv in metres / uv_scale_m.
Mesh makeBox(const Eigen::Vector3d& centre_m, const Eigen::Vector3d& size_m, double yaw_rad, Material material,
             double uv_scale_m = 4.0);
/// A planar quad with corners c0..c3 (counter-clockwise seen from the side its normal faces).
Mesh makeQuad(const std::array<Eigen::Vector3d, 4>& corners_m, Material material);

}  // namespace tamar::scenes
