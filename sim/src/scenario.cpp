#include "tamar/sim/scenario.hpp"

#include "tamar/sim/key_suggestion.hpp"

#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

namespace tamar::sim {
namespace {

// Reads one YAML mapping, remembering which keys were used so that unknown ones are reported.
class Reader {
 public:
  Reader(const YAML::Node& node, std::string prefix, const std::string& source)
      : node_(node), prefix_(std::move(prefix)), source_(source) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) fail(node_, prefix_.empty() ? "<root>" : prefix_, "must be a mapping");
  }

  [[noreturn]] void fail(const YAML::Node& at, const std::string& key, const std::string& why) const {
    std::ostringstream s;
    s << source_;
    if (at && at.Mark().line >= 0) s << ":" << at.Mark().line + 1;
    s << ": key '" << key << "': " << why;
    throw ScenarioError(s.str());
  }

  std::string dotted(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

  YAML::Node child(const std::string& key) {
    used_.insert(key);
    if (!node_ || !node_.IsMap()) return YAML::Node();
    return node_[key];
  }

  template <typename T>
  void get(const std::string& key, T& out) {
    const YAML::Node n = child(key);
    if (!n || n.IsNull()) return;  // keep the default
    if (!n.IsScalar()) fail(n, dotted(key), "must be a scalar");
    try {
      out = n.as<T>();
    } catch (const YAML::Exception&) {
      fail(n, dotted(key), "'" + n.Scalar() + "' is not a valid " + typeName<T>());
    }
  }

  void getVector3(const std::string& key, Eigen::Vector3d& out) {
    const YAML::Node n = child(key);
    if (!n || n.IsNull()) return;
    if (!n.IsSequence() || n.size() != 3) fail(n, dotted(key), "must be a list of 3 numbers");
    for (int i = 0; i < 3; ++i) {
      try {
        out[i] = n[i].as<double>();
      } catch (const YAML::Exception&) {
        fail(n, dotted(key), "element " + std::to_string(i) + " is not a number");
      }
    }
  }

  void getPoints2(const std::string& key, std::vector<Eigen::Vector2d>& out, bool& present) {
    const YAML::Node n = child(key);
    present = n && !n.IsNull();
    if (!present) return;
    if (!n.IsSequence()) fail(n, dotted(key), "must be a list of [a, b] pairs");
    out.clear();
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (!n[i].IsSequence() || n[i].size() != 2) fail(n[i], dotted(key), "entry " + std::to_string(i) + " is not a pair");
      try {
        out.emplace_back(n[i][0].as<double>(), n[i][1].as<double>());
      } catch (const YAML::Exception&) {
        fail(n[i], dotted(key), "entry " + std::to_string(i) + " is not two numbers");
      }
    }
  }

  /// A list of numbers (route.speeds_kn); `present` says whether the key was given.
  void getNumbers(const std::string& key, std::vector<double>& out, bool& present) {
    const YAML::Node n = child(key);
    present = n && !n.IsNull();
    if (!present) return;
    if (!n.IsSequence()) fail(n, dotted(key), "must be a list of numbers");
    out.clear();
    for (std::size_t i = 0; i < n.size(); ++i) {
      try {
        out.push_back(n[i].as<double>());
      } catch (const YAML::Exception&) {
        fail(n[i], dotted(key), "entry " + std::to_string(i) + " is not a number");
      }
    }
  }

  /// Rejects keys that were never asked for.
  void finish() const {
    if (!node_ || !node_.IsMap()) return;
    for (const auto& kv : node_) {
      const std::string k = kv.first.as<std::string>();
      if (!used_.count(k))
        fail(kv.first, dotted(k), "unknown key" + unknownKeyHint(k, {used_.begin(), used_.end()}, prefix_));
    }
  }

  const YAML::Node& node() const { return node_; }
  const std::string& source() const { return source_; }

 private:
  template <typename T>
  static const char* typeName() {
    if constexpr (std::is_same_v<T, bool>) return "boolean (true/false)";
    else if constexpr (std::is_integral_v<T>) return "integer";
    else if constexpr (std::is_floating_point_v<T>) return "number";
    else return "string";
  }
  YAML::Node node_;
  std::string prefix_;
  const std::string& source_;
  std::set<std::string> used_;
};

void readTiming(Reader& r, SensorTiming& t) {
  r.get("rate_hz", t.rate_hz);
  r.get("offset_s", t.offset_s);
  r.get("jitter_s", t.jitter_s);
}

void readMounting(Reader& parent, const std::string& key, Mounting& m) {
  Reader r(parent.child(key), parent.dotted(key), parent.source());
  r.getVector3("position_in_body_m", m.position_in_body_m);
  r.getVector3("rpy_deg", m.rpy_deg);
  r.finish();
}

// Runs a validate() and reports its failure against the file, at the section's line.
template <typename F>
void checked(const Reader& r, const std::string& section, F&& validate) {
  try {
    validate();
  } catch (const std::invalid_argument& e) {
    std::string what = e.what();
    // "Struct.field: why" or "section.field: why" -> key section.field
    std::string key = section, why = what;
    const auto colon = what.find(": ");
    if (colon != std::string::npos) {
      std::string field = what.substr(0, colon);
      const auto dot = field.find('.');
      key = dot == std::string::npos ? section + "." + field : section + "." + field.substr(dot + 1);
      if (field.rfind(section + ".", 0) == 0) key = field;
      why = what.substr(colon + 2);
    }
    // Point at the offending key's line when it is in the file, else at the section.
    const std::string leaf = key.substr(key.rfind('.') + 1);
    YAML::Node at = r.node();
    if (at && at.IsMap() && at[leaf]) at = at[leaf];
    r.fail(at, key, why);
  }
}

}  // namespace

// ---- world bounds: what scales memory and time beyond each key's own range -----------------
// Each key has its range; together they can still ask for more than a machine has: a day at
// 10 kHz is 8.6e8 messages. Every stream is bounded by its message count over the run.
void checkMessageBudget(const Scenario& s) {
  const std::pair<const char*, double> streams[] = {{"truth_rate_hz", s.truth_rate_hz},
                                                    {"imu.rate_hz", s.imu.timing.rate_hz},
                                                    {"gps.rate_hz", s.gps.timing.rate_hz},
                                                    {"camera.rate_hz", s.camera.timing.rate_hz}};
  for (const auto& [key, rate_hz] : streams)
    if (!(s.duration_s * rate_hz <= kMaxMessagesPerStream))
      throw std::invalid_argument(std::string("duration_s: ") + key + " x duration_s is " +
                                  std::to_string(static_cast<long long>(s.duration_s * rate_hz)) +
                                  " messages; at most 5e7 per stream (shorten the run or lower the rate)");
}

void Scenario::validate() const {
  if (name.empty()) throw std::invalid_argument("name: must not be empty");
  if (!(duration_s > 0 && duration_s <= 86400)) throw std::invalid_argument("duration_s: must be in (0, 86400]");
  if (!(physics_step_s >= 0.0005 && physics_step_s <= 0.005))
    throw std::invalid_argument("physics_step_s: must be in [0.0005, 0.005]");
  if (!(truth_rate_hz > 0 && truth_rate_hz <= 1000)) throw std::invalid_argument("truth_rate_hz: must be in (0, 1000]");
  origin.validate();
  waves.validate();
  boat.validate();
  route.validate();
  imu.validate();
  gps.validate();
  outage.validate();
  camera.validate();
  current.validate();
  wind.validate();
  checkMessageBudget(*this);
}

Scenario parseScenario(const YAML::Node& root, const std::string& source) {
  Scenario s;
  s.source = source;
  Reader r(root, "", source);
  r.get("name", s.name);
  r.get("description", s.description);
  r.get("seed", s.seed);
  r.get("duration_s", s.duration_s);
  r.get("physics_step_s", s.physics_step_s);
  r.get("truth_rate_hz", s.truth_rate_hz);
  if (s.name.empty()) r.fail(root["name"], "name", "must not be empty");
  if (!(s.duration_s > 0 && s.duration_s <= 86400)) r.fail(root["duration_s"], "duration_s", "must be in (0, 86400]");
  if (!(s.physics_step_s >= 0.0005 && s.physics_step_s <= 0.005))
    r.fail(root["physics_step_s"], "physics_step_s", "must be in [0.0005, 0.005]");
  if (!(s.truth_rate_hz > 0 && s.truth_rate_hz <= 1000))
    r.fail(root["truth_rate_hz"], "truth_rate_hz", "must be in (0, 1000]");
  {
    Reader o(r.child("origin"), "origin", source);
    o.get("latitude_deg", s.origin.latitude_deg);
    o.get("longitude_deg", s.origin.longitude_deg);
    o.get("height_m", s.origin.height_m);
    o.finish();
    checked(o, "origin", [&] { s.origin.validate(); });
  }
  {
    Reader w(r.child("waves"), "waves", source);
    std::string spectrum = s.waves.spectrum == WaveSpectrum::kJonswap             ? "jonswap"
                           : s.waves.spectrum == WaveSpectrum::kPiersonMoskowitz ? "pierson_moskowitz"
                                                                                 : "regular";
    w.get("spectrum", spectrum);
    if (spectrum == "jonswap") s.waves.spectrum = WaveSpectrum::kJonswap;
    else if (spectrum == "pierson_moskowitz") s.waves.spectrum = WaveSpectrum::kPiersonMoskowitz;
    else if (spectrum == "regular") s.waves.spectrum = WaveSpectrum::kRegular;
    else w.fail(w.node()["spectrum"], "waves.spectrum", "'" + spectrum + "' is not jonswap, pierson_moskowitz or regular");
    w.get("significant_height_m", s.waves.significant_height_m);
    w.get("peak_period_s", s.waves.peak_period_s);
    w.get("direction_deg", s.waves.direction_deg);
    w.get("spreading_exponent", s.waves.spreading_exponent);
    w.get("jonswap_gamma", s.waves.jonswap_gamma);
    w.get("components", s.waves.components);
    w.get("depth_m", s.waves.depth_m);
    w.get("steepness", s.waves.steepness);
    w.finish();
    checked(w, "waves", [&] { s.waves.validate(); });
  }
  {
    // The tidal stream (sim/world.hpp; docs/scenarios.md).
    Reader c(r.child("current"), "current", source);
    CurrentOptions& o = s.current;
    c.get("speed_mps", o.speed_mps);
    bool axis = false;
    c.getPoints2("axis_enu_m", o.axis_enu_m, axis);
    c.get("width_m", o.width_m);
    c.get("variation", o.variation);
    c.get("wavelength_m", o.wavelength_m);
    c.get("tide_time_h", o.tide_time_h);
    c.get("turbulence_mps", o.turbulence_mps);
    c.get("turbulence_tau_s", o.turbulence_tau_s);
    c.get("turbulence_length_m", o.turbulence_length_m);
    c.finish();
    checked(c, "current", [&] { o.validate(); });
  }
  {
    Reader w(r.child("wind"), "wind", source);
    WindOptions& o = s.wind;
    w.get("speed_mps", o.speed_mps);
    w.get("direction_deg", o.direction_deg);
    w.get("gust_std_mps", o.gust_std_mps);
    w.get("gust_tau_s", o.gust_tau_s);
    w.finish();
    checked(w, "wind", [&] { o.validate(); });
  }
  {
    Reader b(r.child("boat"), "boat", source);
    BoatOptions& o = s.boat;
    b.get("mass_kg", o.mass_kg);
    b.get("hull_length_m", o.hull_length_m);
    b.get("hull_beam_m", o.hull_beam_m);
    b.get("hull_separation_m", o.hull_separation_m);
    b.get("hull_height_m", o.hull_height_m);
    b.get("com_height_m", o.com_height_m);
    b.get("roll_gyration_m", o.roll_gyration_m);
    b.get("pitch_gyration_m", o.pitch_gyration_m);
    b.get("yaw_gyration_m", o.yaw_gyration_m);
    b.get("samples_per_hull", o.samples_per_hull);
    b.get("water_density_kgpm3", o.water_density_kgpm3);
    b.get("surge_drag_linear_nspm", o.surge_drag_linear_nspm);
    b.get("surge_drag_quadratic_ns2pm2", o.surge_drag_quadratic_ns2pm2);
    b.get("sway_drag_linear_nspm", o.sway_drag_linear_nspm);
    b.get("sway_drag_quadratic_ns2pm2", o.sway_drag_quadratic_ns2pm2);
    b.get("heave_damping_nspm", o.heave_damping_nspm);
    b.get("max_thrust_n", o.max_thrust_n);
    b.get("yaw_disturbance_nm", o.yaw_disturbance_nm);
    b.get("yaw_disturbance_tau_s", o.yaw_disturbance_tau_s);
    b.get("windage_area_m2", o.windage_area_m2);
    b.get("wind_drag_coefficient", o.wind_drag_coefficient);
    b.get("windage_centre_x_m", o.windage_centre_x_m);
    b.get("windage_height_m", o.windage_height_m);
    b.finish();
    checked(b, "boat", [&] { o.validate(); });
  }
  {
    Reader ro(r.child("route"), "route", source);
    RouteOptions& o = s.route;
    bool enu = false, deg = false;
    std::vector<Eigen::Vector2d> latlon;
    ro.getPoints2("waypoints_enu_m", o.waypoints_enu_m, enu);
    ro.getPoints2("waypoints_deg", latlon, deg);
    if (enu == deg)
      ro.fail(ro.node(), "route.waypoints_enu_m", "give exactly one of waypoints_enu_m or waypoints_deg ([lat, lon])");
    if (deg) {
      const LocalTangentPlane plane(s.origin);
      o.waypoints_enu_m.clear();
      for (const auto& ll : latlon) {
        if (std::fabs(ll.x()) > 90 || std::fabs(ll.y()) > 180)
          ro.fail(ro.node()["waypoints_deg"], "route.waypoints_deg", "latitude/longitude out of range");
        o.waypoints_enu_m.push_back(plane.toEnu({ll.x(), ll.y(), s.origin.height_m}).head<2>());
      }
    }
    ro.get("speed_kn", o.speed_kn);
    ro.get("lookahead_m", o.lookahead_m);
    ro.get("heading_kp", o.heading_kp);
    ro.get("heading_kd", o.heading_kd);
    ro.get("speed_kp", o.speed_kp);
    ro.get("speed_ki", o.speed_ki);
    bool speeds = false;
    ro.getNumbers("speeds_kn", o.speeds_kn, speeds);
    if (speeds && o.speeds_kn.size() != o.waypoints_enu_m.size())
      ro.fail(ro.node()["speeds_kn"], "route.speeds_kn",
              "has " + std::to_string(o.speeds_kn.size()) + " speeds for " + std::to_string(o.waypoints_enu_m.size()) +
                  " waypoints (one per waypoint)");
    ro.get("start_hold_s", o.start_hold_s);
    ro.finish();
    checked(ro, "route", [&] { o.validate(); });
  }
  {
    Reader i(r.child("imu"), "imu", source);
    ImuOptions& o = s.imu;
    // The grade sets every noise figure first; the keys below override single ones.
    std::string grade = "siimu02";
    i.get("grade", grade);
    if (grade != "siimu02" && grade != "mems") i.fail(i.node()["grade"], "imu.grade", "'" + grade + "' is not siimu02 or mems");
    o = imuGrade(grade);
    readTiming(i, o.timing);
    i.get("gyroscope_noise_density", o.gyroscope_noise_density);
    i.get("gyroscope_random_walk", o.gyroscope_random_walk);
    i.get("accelerometer_noise_density", o.accelerometer_noise_density);
    i.get("accelerometer_random_walk", o.accelerometer_random_walk);
    i.get("gyroscope_turn_on_bias_radps", o.gyroscope_turn_on_bias_radps);
    i.get("accelerometer_turn_on_bias_mps2", o.accelerometer_turn_on_bias_mps2);
    i.get("scale_factor_ppm", o.scale_factor_ppm);
    i.get("misalignment_rad", o.misalignment_rad);
    readMounting(i, "mounting", o.mounting);
    i.get("legacy_log", o.legacy_log);
    i.get("legacy_log_rate_hz", o.legacy_log_rate_hz);
    i.get("temperature_c", o.temperature_c);
    i.get("resonator_hz", o.resonator_hz);
    i.finish();
    checked(i, "imu", [&] { o.validate(); });
  }
  {
    Reader g(r.child("gps"), "gps", source);
    GpsOptions& o = s.gps;
    readTiming(g, o.timing);
    g.get("horizontal_noise_m", o.horizontal_noise_m);
    g.get("vertical_noise_m", o.vertical_noise_m);
    g.get("bias_random_walk_m", o.bias_random_walk_m);
    g.get("bias_time_constant_s", o.bias_time_constant_s);
    g.get("latency_s", o.latency_s);
    g.get("speed_noise_mps", o.speed_noise_mps);
    g.get("hdop", o.hdop);
    g.get("satellites", o.satellites);
    readMounting(g, "antenna", o.antenna);
    g.get("dropout_rate_per_hour", o.dropout_rate_per_hour);
    g.get("dropout_mean_length_s", o.dropout_mean_length_s);
    g.get("talker", o.talker);
    g.get("geoid_separation_m", o.geoid_separation_m);
    g.finish();
    checked(g, "gps", [&] { o.validate(); });
  }
  {
    Reader o(r.child("outage"), "outage", source);
    o.get("enabled", s.outage.enabled);
    o.get("start_s", s.outage.start_s);
    o.get("end_s", s.outage.end_s);
    o.finish();
    checked(o, "outage", [&] { s.outage.validate(); });
  }
  {
    Reader c(r.child("camera"), "camera", source);
    CameraOptions& o = s.camera;
    readTiming(c, o.timing);
    c.get("exposure_s", o.exposure_s);
    {
      Reader k(c.child("intrinsics"), "camera.intrinsics", source);
      PinholeRadtan& p = o.intrinsics;
      k.get("width_px", p.width_px);
      k.get("height_px", p.height_px);
      k.get("fx_px", p.fx_px);
      k.get("fy_px", p.fy_px);
      k.get("cx_px", p.cx_px);
      k.get("cy_px", p.cy_px);
      k.get("k1", p.k1);
      k.get("k2", p.k2);
      k.get("p1", p.p1);
      k.get("p2", p.p2);
      k.finish();
    }
    readMounting(c, "mounting", o.mounting);
    {
      Reader k(c.child("sensor"), "camera.sensor", source);
      sim::CameraSensorOptions& q = o.sensor;
      k.get("enabled", q.enabled);
      k.get("full_well_e", q.full_well_e);
      k.get("read_noise_e", q.read_noise_e);
      k.get("auto_exposure", q.auto_exposure);
      k.get("ae_target", q.ae_target);
      k.get("ae_time_constant_s", q.ae_time_constant_s);
      k.get("gain_min", q.gain_min);
      k.get("gain_max", q.gain_max);
      k.get("gain", q.gain);
      k.get("vignetting", q.vignetting);
      k.get("psf_sigma_px", q.psf_sigma_px);
      k.get("motion_blur", q.motion_blur);
      k.finish();
      checked(k, "camera.sensor", [&] { q.validate(); });
    }
    c.finish();
    checked(c, "camera", [&] { o.validate(); });
  }
  s.scene = YAML::Clone(r.child("scene"));
  s.estimator = YAML::Clone(r.child("estimator"));
  r.finish();
  try {
    checkMessageBudget(s);
  } catch (const std::invalid_argument& e) {
    r.fail(root["duration_s"] ? root["duration_s"] : root, "duration_s", std::string(e.what()).substr(12));
  }
  return s;
}

Scenario loadScenario(const std::filesystem::path& path) { return loadScenario(path, {}); }

YAML::Node loadScenarioDocument(const std::filesystem::path& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(path.string() + ": cannot open the scenario file");
  YAML::Node root;
  try {
    root = YAML::Load(in);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(path.string() + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw ScenarioError(path.string() + ": a scenario must be a YAML mapping");
  for (const auto& o : overrides) applyOverride(root, o);
  return root;
}

Scenario loadScenario(const std::filesystem::path& path, const std::vector<std::string>& overrides) {
  const YAML::Node root = loadScenarioDocument(path, overrides);
  return parseScenario(root, overrides.empty() ? path.string() : path.string() + " + overrides");
}

void applyOverride(YAML::Node& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ScenarioError("override '" + assignment + "': expected dotted.key=value");
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    parts.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  for (const auto& p : parts)
    if (p.empty()) throw ScenarioError("override '" + assignment + "': empty key segment");
  YAML::Node parsed;
  try {
    parsed = YAML::Load(value);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError("override '" + assignment + "': value is not valid YAML: " + e.msg);
  }
  // Walk down, creating mappings as needed (yaml-cpp nodes are references).
  std::vector<YAML::Node> chain{root};
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = chain.back()[parts[i]];
    if (next && !next.IsNull() && !next.IsMap())
      throw ScenarioError("override '" + assignment + "': '" + parts[i] + "' is not a section");
    if (!next || next.IsNull()) {
      chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
      next = chain.back()[parts[i]];
    }
    chain.push_back(next);
  }
  chain.back()[parts.back()] = parsed;
}

std::filesystem::path builtinScenarioDir() {
  if (const char* env = std::getenv("TAMAR_SCENARIOS"); env && *env) return env;
  return TAMAR_SCENARIO_DIR;
}

std::filesystem::path builtinScenarioPath(const std::string& name) {
  const auto dir = builtinScenarioDir();
  const auto p = dir / (name + ".yaml");
  if (std::filesystem::exists(p)) return p;
  std::string names;
  if (std::filesystem::is_directory(dir))
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().extension() == ".yaml") names += (names.empty() ? "" : ", ") + e.path().stem().string();
  throw ScenarioError("no built-in scenario '" + name + "' in " + dir.string() + " (have: " + names + ")");
}

}  // namespace tamar::sim
