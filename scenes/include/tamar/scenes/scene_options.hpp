// Options of the procedural estuary and of the renderer: plain structs with in-class defaults and
// validate(). YAML loading is a free function beside them (the scenario's `scene:` section).
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

namespace tamar::scenes {

/// How metric depth is stored in the depth buffer (docs/rendering.md has the measurements).
enum class DepthMode {
  /// Window depth d = ln(z/near)/ln(far/near), uniform relative precision (the default). Written
  /// per vertex on the detail meshes (trees, reeds, boats: the rasteriser interpolates it, so
  /// llvmpipe keeps its early depth test there; within ~ln(z_max/z_min)^2 / 8 of z across a
  /// triangle, measured <= 5e-4), per fragment (exact) on terrain, hills, buildings and water
  /// (docs/rendering.md, "Depth").
  kLogarithmic,
  kLogarithmicFragment,  ///< the same d computed per fragment (gl_FragDepth): exact, no early depth test
  kStandard,             ///< OpenGL's hyperbolic depth, as VTK writes it (kept to measure against)
};
std::string toString(DepthMode m);
DepthMode depthModeFromString(const std::string& s);  ///< throws std::invalid_argument

/// The procedural estuary. Distances are from the route (the channel's sailing line), metres.
/// Port is the left of the direction of travel, where the side-looking camera looks.
struct SceneOptions {
  // Banks: the lateral distance from the route to each waterline varies smoothly along the route
  // between min and max (seeded). 25..150 on both sides gives channels 50-300 m wide.
  // The paper's extremes: port 4..8 (the bank a few metres away) and port 1100..1400 (only
  // features beyond a kilometre visible).
  double port_bank_min_m = 25.0;
  double port_bank_max_m = 150.0;
  double starboard_bank_min_m = 25.0;
  double starboard_bank_max_m = 150.0;
  double bank_wavelength_m = 250.0;  ///< typical length of a bend of the bank
  double route_margin_m = 900.0;     ///< the channel continues this far beyond the route's ends

  // What stands on the banks.
  double mud_flat_max_m = 20.0;        ///< widest mud flat between water and bank
  double quay_fraction = 0.25;         ///< fraction of the bank length built up as stone quay
  double boats_per_km = 14.0;          ///< moored boats per km of bank
  double buildings_per_km = 18.0;      ///< buildings per km of bank (behind quays mostly)
  double trees_per_km = 320.0;         ///< trees per km of bank on the wooded slopes
  double reeds_fraction = 0.5;         ///< fraction of the natural bank edged with reeds
  double valley_height_min_m = 30.0;   ///< the valley sides rise this much from the banks ...
  double valley_height_max_m = 80.0;   ///< ... up to this (seeded, varying along the river)
  /// A landmark on the port bank at arc length landmark_s_m of the route: none, viaduct
  /// (Calstock's railway viaduct), cotehele_quay (quay and its buildings), lime_kilns (Halton
  /// Quay), wooded_bends (Bohetherick: dense woods down to the water).
  std::string landmark = "none";
  double landmark_s_m = 100.0;
  // Beyond the valley rims, a dissected plateau rising inland to the uplands (Kit Hill, 334 m,
  // stands ~4 km from Calstock; Hingston Down and Dartmoor's edge beyond). Its height above the
  // rims is about hill_height_max_m t^upland_exponent (broad domes +-20 %), t = 0 at
  // hill_distance_min_m and 1 at upland_distance_m (rounding over beyond, at most 1.25), cut by
  // combes up to hill_dissection of it deep. It grows faster than the distance, so that seen from
  // the river the uplands stand above the nearer rims (a higher elevation angle) and make the
  // skyline, 3.5-5 km away (docs/rendering.md, "The plateau and the uplands").
  double hill_height_max_m = 400.0;    ///< the uplands stand this much above the valley rims
  double hill_distance_min_m = 1000.0; ///< the plateau starts rising here (at the rims)
  double upland_distance_m = 3500.0;   ///< and reaches the uplands' height here
  double hill_distance_max_m = 5000.0; ///< the uplands end here (the far ring of the scene)
  double upland_exponent = 1.5;        ///< >= 1: the farther, the higher in elevation angle
  double hill_dissection = 0.4;        ///< combes cut up to this fraction of the plateau's height

  // Sky, light, atmosphere.
  double sun_elevation_deg = 32.0;
  double sun_azimuth_deg = 210.0;      ///< clockwise from north
  double cloud_cover = 0.45;           ///< 0 clear .. 1 overcast
  double haze_visibility_m = 9000.0;   ///< distance where haze reaches 63 %; 0 disables haze

  // Renderer.
  double detail_range_m = 700.0;       ///< LOD: trees, boats, reeds beyond this are not drawn
  double near_clip_m = 0.5;
  double far_clip_m = 20000.0;
  DepthMode depth_mode = DepthMode::kLogarithmic;
  int water_rings = 56;                ///< water mesh: rings from the camera out to far_clip
  int water_sectors = 56;              ///< water mesh: sectors across the field of view
  double water_wave_range_m = 600.0;   ///< the wave field is sampled up to here; flat beyond
  bool reflections = true;             ///< planar reflection of the world in the water (2nd pass)
  double reflection_scale = 0.5;       ///< resolution of the reflection pass, fraction of the canvas
  double reflection_distortion = 1.0;  ///< how strongly the wave slopes displace the reflection

  /// Throws std::invalid_argument naming the field when a value is unusable.
  void validate() const;
};

/// Reads a scenario's `scene:` mapping (config::Reader). Every key is optional (defaults above);
/// unknown keys, wrong types and invalid values throw config::ConfigError (a
/// std::invalid_argument) reading "<where>:<line>: key 'scene.<key>': <why>", `where` being the
/// file. A null node gives the defaults.
SceneOptions loadSceneOptions(const YAML::Node& node, const std::string& where);

}  // namespace tamar::scenes
