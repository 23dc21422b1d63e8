#include "tamar/scenes/scene_options.hpp"

#include <cmath>
#include <stdexcept>

#include "tamar/config/reader.hpp"

namespace tamar::scenes {

std::string toString(DepthMode m) {
  switch (m) {
    case DepthMode::kLogarithmic: return "logarithmic";
    case DepthMode::kLogarithmicFragment: return "logarithmic_fragment";
    default: return "standard";
  }
}

DepthMode depthModeFromString(const std::string& s) {
  if (s == "logarithmic") return DepthMode::kLogarithmic;
  if (s == "logarithmic_fragment") return DepthMode::kLogarithmicFragment;
  if (s == "standard") return DepthMode::kStandard;
  throw std::invalid_argument("depth_mode must be 'logarithmic', 'logarithmic_fragment' or 'standard', not '" + s + "'");
}

void SceneOptions::validate() const {
  auto bad = [](const std::string& field, const std::string& why) {
    throw std::invalid_argument("SceneOptions." + field + ": " + why);
  };
  auto finite_pos = [&](double v, const char* field) {
    if (!std::isfinite(v) || v <= 0.0) bad(field, "must be finite and > 0");
  };
  auto fraction = [&](double v, const char* field) {
    if (!std::isfinite(v) || v < 0.0 || v > 1.0) bad(field, "must be in [0, 1]");
  };
  auto non_neg = [&](double v, const char* field) {
    if (!std::isfinite(v) || v < 0.0) bad(field, "must be finite and >= 0");
  };
  if (!(port_bank_min_m >= 2.0)) bad("port_bank_min_m", "must be >= 2 (the camera needs water in front)");
  if (!(port_bank_max_m >= port_bank_min_m)) bad("port_bank_max_m", "must be >= port_bank_min_m");
  if (!(starboard_bank_min_m >= 2.0)) bad("starboard_bank_min_m", "must be >= 2");
  if (!(starboard_bank_max_m >= starboard_bank_min_m))
    bad("starboard_bank_max_m", "must be >= starboard_bank_min_m");
  if (port_bank_max_m > 3000.0) bad("port_bank_max_m", "must be <= 3000");
  if (starboard_bank_max_m > 3000.0) bad("starboard_bank_max_m", "must be <= 3000");
  if (!(bank_wavelength_m >= 20.0) || !std::isfinite(bank_wavelength_m)) bad("bank_wavelength_m", "must be >= 20");
  non_neg(route_margin_m, "route_margin_m");
  if (route_margin_m > 10'000.0) bad("route_margin_m", "must be <= 10000 (the channel is built in full)");
  non_neg(mud_flat_max_m, "mud_flat_max_m");
  fraction(quay_fraction, "quay_fraction");
  non_neg(boats_per_km, "boats_per_km");
  non_neg(buildings_per_km, "buildings_per_km");
  non_neg(trees_per_km, "trees_per_km");
  if (boats_per_km > 200 || buildings_per_km > 200 || trees_per_km > 2000)
    bad("boats_per_km/buildings_per_km/trees_per_km", "too dense (limits 200/200/2000)");
  fraction(reeds_fraction, "reeds_fraction");
  non_neg(hill_height_max_m, "hill_height_max_m");
  non_neg(valley_height_min_m, "valley_height_min_m");
  if (!(valley_height_max_m >= valley_height_min_m && valley_height_max_m <= 400.0))
    bad("valley_height_max_m", "must be in [valley_height_min_m, 400]");
  if (landmark != "none" && landmark != "viaduct" && landmark != "cotehele_quay" && landmark != "lime_kilns" &&
      landmark != "wooded_bends")
    bad("landmark", "must be none, viaduct, cotehele_quay, lime_kilns or wooded_bends, not '" + landmark + "'");
  if (!std::isfinite(landmark_s_m)) bad("landmark_s_m", "must be finite");
  finite_pos(hill_distance_min_m, "hill_distance_min_m");
  if (!(upland_distance_m > hill_distance_min_m) || !std::isfinite(upland_distance_m))
    bad("upland_distance_m", "must be finite and > hill_distance_min_m");
  if (!(hill_distance_max_m >= upland_distance_m))
    bad("hill_distance_max_m", "must be >= upland_distance_m");
  if (!(upland_exponent >= 1.0 && upland_exponent <= 4.0))
    bad("upland_exponent", "must be in [1, 4] (below 1 the near rims hide the uplands)");
  fraction(hill_dissection, "hill_dissection");
  if (!(sun_elevation_deg > 0.0 && sun_elevation_deg <= 90.0)) bad("sun_elevation_deg", "must be in (0, 90]");
  if (!std::isfinite(sun_azimuth_deg)) bad("sun_azimuth_deg", "must be finite");
  fraction(cloud_cover, "cloud_cover");
  non_neg(haze_visibility_m, "haze_visibility_m");
  finite_pos(detail_range_m, "detail_range_m");
  finite_pos(near_clip_m, "near_clip_m");
  if (!(far_clip_m > near_clip_m * 10.0) || !std::isfinite(far_clip_m)) bad("far_clip_m", "must be > 10 near_clip_m");
  if (far_clip_m < hill_distance_max_m + port_bank_max_m)
    bad("far_clip_m", "must reach beyond the far hills (hill_distance_max_m + port_bank_max_m)");
  if (water_rings < 4 || water_rings > 400) bad("water_rings", "must be in 4..400");
  if (water_sectors < 4 || water_sectors > 400) bad("water_sectors", "must be in 4..400");
  non_neg(water_wave_range_m, "water_wave_range_m");
  if (!(reflection_scale >= 0.1 && reflection_scale <= 1.0)) bad("reflection_scale", "must be in [0.1, 1]");
  if (!(reflection_distortion >= 0.0 && reflection_distortion <= 10.0))
    bad("reflection_distortion", "must be in [0, 10]");
}

SceneOptions loadSceneOptions(const YAML::Node& node, const std::string& where) {
  SceneOptions o;
  config::Reader r(node, "scene", where);
  r.get("port_bank_min_m", o.port_bank_min_m);
  r.get("port_bank_max_m", o.port_bank_max_m);
  r.get("starboard_bank_min_m", o.starboard_bank_min_m);
  r.get("starboard_bank_max_m", o.starboard_bank_max_m);
  r.get("bank_wavelength_m", o.bank_wavelength_m);
  r.get("route_margin_m", o.route_margin_m);
  r.get("mud_flat_max_m", o.mud_flat_max_m);
  r.get("quay_fraction", o.quay_fraction);
  r.get("boats_per_km", o.boats_per_km);
  r.get("buildings_per_km", o.buildings_per_km);
  r.get("trees_per_km", o.trees_per_km);
  r.get("reeds_fraction", o.reeds_fraction);
  r.get("hill_height_max_m", o.hill_height_max_m);
  r.get("hill_distance_min_m", o.hill_distance_min_m);
  r.get("hill_distance_max_m", o.hill_distance_max_m);
  r.get("upland_distance_m", o.upland_distance_m);
  r.get("upland_exponent", o.upland_exponent);
  r.get("hill_dissection", o.hill_dissection);
  r.get("sun_elevation_deg", o.sun_elevation_deg);
  r.get("sun_azimuth_deg", o.sun_azimuth_deg);
  r.get("cloud_cover", o.cloud_cover);
  r.get("haze_visibility_m", o.haze_visibility_m);
  r.get("detail_range_m", o.detail_range_m);
  r.get("near_clip_m", o.near_clip_m);
  r.get("far_clip_m", o.far_clip_m);
  r.get("water_wave_range_m", o.water_wave_range_m);
  r.get("water_rings", o.water_rings);
  r.get("water_sectors", o.water_sectors);
  r.get("valley_height_min_m", o.valley_height_min_m);
  r.get("valley_height_max_m", o.valley_height_max_m);
  r.get("landmark_s_m", o.landmark_s_m);
  r.get("landmark", o.landmark);
  r.get("reflection_scale", o.reflection_scale);
  r.get("reflection_distortion", o.reflection_distortion);
  r.get("reflections", o.reflections);
  r.getAs("depth_mode", o.depth_mode, depthModeFromString);
  r.finish();
  r.validated("scene", [&] { o.validate(); });
  return o;
}

}  // namespace tamar::scenes
