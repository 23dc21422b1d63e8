// libFuzzer, structure-aware: the scenario loader on YAML documents the bytes compose from the
// loader's own keys (sections, leaves, a few unknown ones) and hostile values (NaN, inf, huge,
// negative, lists of the wrong length, nested maps, raw junk), plus --set style overrides.
// Invariants: parseScenario either throws ScenarioError (never another exception, never a crash
// or a hang) or returns a scenario that validate() accepts, whose route is inside the world's
// bounds and whose streams are inside the message budget.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_input.hpp"
#include "tamar/sim/scenario.hpp"

namespace {

struct Section {
  const char* name;
  std::vector<const char*> keys;
};

const std::vector<Section>& sections() {
  static const std::vector<Section> s = {
      {"", {"name", "description", "seed", "duration_s", "physics_step_s", "truth_rate_hz", "bogus"}},
      {"origin", {"latitude_deg", "longitude_deg", "height_m"}},
      {"waves", {"spectrum", "significant_height_m", "peak_period_s", "direction_deg", "spreading_exponent",
                 "jonswap_gamma", "components", "depth_m", "steepness"}},
      {"boat", {"mass_kg", "hull_length_m", "hull_beam_m", "hull_separation_m", "hull_height_m", "com_height_m",
                "roll_gyration_m", "pitch_gyration_m", "yaw_gyration_m", "samples_per_hull", "max_thrust_n",
                "yaw_disturbance_nm", "yaw_disturbance_tau_s", "surge_drag_linear_nspm"}},
      {"route", {"waypoints_enu_m", "waypoints_deg", "speed_kn", "lookahead_m", "heading_kp", "speed_ki"}},
      {"imu", {"rate_hz", "offset_s", "jitter_s", "gyroscope_noise_density", "scale_factor_ppm", "legacy_log",
               "temperature_c", "resonator_hz", "mounting"}},
      {"gps", {"rate_hz", "horizontal_noise_m", "latency_s", "hdop", "satellites", "talker", "geoid_separation_m",
               "dropout_rate_per_hour", "dropout_mean_length_s", "antenna"}},
      {"outage", {"enabled", "start_s", "end_s"}},
      {"camera", {"rate_hz", "exposure_s", "intrinsics", "mounting"}},
      {"current", {"speed_mps", "direction_deg", "bogus"}},
      {"wind", {"speed_mps", "direction_deg", "bogus"}},
  };
  return s;
}

std::string scalar(tamar::fuzz::Bytes& in) {
  static const char* const kWords[] = {"true", "false", "jonswap", "regular", "GP", "gp", "x", "~", "null", "[", "{"};
  switch (in.pick(6)) {
    case 0: return kWords[in.pick(sizeof kWords / sizeof *kWords)];
    case 1: return "'" + in.raw(12) + "'";
    default: {
      std::string n = in.number();
      if (n == "nan" || n == "-nan") return ".nan";  // YAML's spellings too
      if (n == "inf") return in.pick(2) ? ".inf" : "inf";
      if (n == "-inf") return "-.inf";
      return n.empty() ? "0" : n;
    }
  }
}

std::string value(tamar::fuzz::Bytes& in, const std::string& key, int depth) {
  if (key == "waypoints_enu_m" || key == "waypoints_deg") {
    std::string v = "[";
    const std::size_t n = in.pick(6);
    for (std::size_t k = 0; k < n; ++k) {
      if (k) v += ", ";
      v += in.pick(10) ? "[" + scalar(in) + ", " + scalar(in) + "]" : "[" + scalar(in) + "]";
    }
    return v + "]";
  }
  if ((key == "mounting" || key == "antenna") && depth < 2)
    return "{position_in_body_m: [" + scalar(in) + ", " + scalar(in) + ", " + scalar(in) + "], rpy_deg: [" + scalar(in) +
           ", 0, " + scalar(in) + "]}";
  if (key == "intrinsics" && depth < 2)
    return "{width_px: " + scalar(in) + ", height_px: " + scalar(in) + ", fx_px: " + scalar(in) + ", k1: " + scalar(in) + "}";
  if (in.pick(12) == 0) return "[" + scalar(in) + ", " + scalar(in) + "]";  // a list where a scalar belongs
  return scalar(in);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tamar::fuzz::Bytes in(data, size);
  // Most documents start from a valid route so that the other keys get checked too.
  std::string doc = "name: fuzz\n";
  std::vector<std::string> body(sections().size());
  if (in.pick(4)) body[4] = "  waypoints_enu_m: [[0, 0], [300, 40], [600, 0]]\n";
  const std::size_t n = in.pick(16);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t si = in.pick(sections().size());
    const auto& sec = sections()[si];
    const std::string key = sec.keys[in.pick(sec.keys.size())];
    body[si] += std::string(si == 0 ? "" : "  ") + key + ": " + value(in, key, 1) + "\n";
  }
  for (std::size_t si = 0; si < body.size(); ++si) {
    if (si == 0) doc += body[0];
    else if (!body[si].empty()) doc += std::string(sections()[si].name) + ":\n" + body[si];
  }
  if (in.pick(8) == 0) doc += in.raw(30) + "\n";
  YAML::Node root;
  try {
    root = YAML::Load(doc);
  } catch (const YAML::Exception&) {
    return 0;  // not YAML: loadScenario reports that before parsing (tested elsewhere)
  }
  if (!root.IsMap()) return 0;
  try {
    if (in.pick(3) == 0) {
      const auto& sec = sections()[1 + in.pick(sections().size() - 1)];
      tamar::sim::applyOverride(root, std::string(sec.name) + "." + sec.keys[in.pick(sec.keys.size())] + "=" + scalar(in));
    }
    const tamar::sim::Scenario s = tamar::sim::parseScenario(root, "fuzz.yaml");
    s.validate();  // parse accepts => validate accepts (throws std::invalid_argument: a crash here)
    for (const auto& p : s.route.waypoints_enu_m)
      if (!p.allFinite() || p.cwiseAbs().maxCoeff() > tamar::sim::RouteOptions::kMaxWaypointDistanceM) std::abort();
    if (!(s.route.lengthM() <= tamar::sim::RouteOptions::kMaxLengthM)) std::abort();
    if (!(s.duration_s * s.imu.timing.rate_hz <= tamar::sim::kMaxMessagesPerStream)) std::abort();
  } catch (const tamar::sim::ScenarioError&) {
  }
  return 0;
}
