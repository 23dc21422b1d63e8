#include "tamar/sim/scenario.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tamar/config/reader.hpp"

namespace tamar::sim {
namespace {

using config::Reader;

void readTiming(Reader& r, SensorTiming& t) {
  r.get("rate_hz", t.rate_hz);
  r.get("offset_s", t.offset_s);
  r.get("jitter_s", t.jitter_s);
}

void readMounting(Reader& parent, const std::string& key, Mounting& m) {
  Reader r(parent, key);
  r.getVector3("position_in_body_m", m.position_in_body_m);
  r.getVector3("rpy_deg", m.rpy_deg);
  r.finish();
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

namespace {

void readOrigin(Reader& r, Scenario& s) {
  Reader o(r, "origin");
  o.get("latitude_deg", s.origin.latitude_deg);
  o.get("longitude_deg", s.origin.longitude_deg);
  o.get("height_m", s.origin.height_m);
  o.finish();
  o.validated("origin", [&] { s.origin.validate(); });
}

void readWaves(Reader& r, Scenario& s) {
  Reader w(r, "waves");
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
  w.validated("waves", [&] { s.waves.validate(); });
}

// The tidal stream (sim/world.hpp; docs/scenarios.md).
void readCurrent(Reader& r, Scenario& s) {
  Reader c(r, "current");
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
  c.validated("current", [&] { o.validate(); });
}

void readWind(Reader& r, Scenario& s) {
  Reader w(r, "wind");
  WindOptions& o = s.wind;
  w.get("speed_mps", o.speed_mps);
  w.get("direction_deg", o.direction_deg);
  w.get("gust_std_mps", o.gust_std_mps);
  w.get("gust_tau_s", o.gust_tau_s);
  w.finish();
  w.validated("wind", [&] { o.validate(); });
}

void readBoat(Reader& r, Scenario& s) {
  Reader b(r, "boat");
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
  b.validated("boat", [&] { o.validate(); });
}

void readRoute(Reader& r, Scenario& s) {
  Reader ro(r, "route");
  RouteOptions& o = s.route;
  bool enu = false, deg = false;
  std::vector<Eigen::Vector2d> latlon;
  ro.getPoints2("waypoints_enu_m", o.waypoints_enu_m, enu);
  ro.getPoints2("waypoints_deg", latlon, deg);
  if (enu == deg)
    ro.fail(ro.node(), "route.waypoints_enu_m", "give exactly one of waypoints_enu_m or waypoints_deg ([lat, lon])");
  if (deg) {
    const wire::LocalTangentPlane plane(s.origin);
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
  ro.validated("route", [&] { o.validate(); });
}

void readImu(Reader& r, Scenario& s) {
  Reader i(r, "imu");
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
  i.validated("imu", [&] { o.validate(); });
}

void readGps(Reader& r, Scenario& s) {
  Reader g(r, "gps");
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
  g.validated("gps", [&] { o.validate(); });
}

void readOutage(Reader& r, Scenario& s) {
  Reader o(r, "outage");
  o.get("enabled", s.outage.enabled);
  o.get("start_s", s.outage.start_s);
  o.get("end_s", s.outage.end_s);
  o.finish();
  o.validated("outage", [&] { s.outage.validate(); });
}

void readCamera(Reader& r, Scenario& s) {
  Reader c(r, "camera");
  CameraOptions& o = s.camera;
  readTiming(c, o.timing);
  c.get("exposure_s", o.exposure_s);
  {
    Reader k(c, "intrinsics");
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
    Reader k(c, "sensor");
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
    k.validated("camera.sensor", [&] { q.validate(); });
  }
  c.finish();
  c.validated("camera", [&] { o.validate(); });
}

}  // namespace

namespace {

void readTopLevel(Reader& r, Scenario& s) {
  r.get("name", s.name);
  r.get("description", s.description);
  r.get("seed", s.seed);
  r.get("duration_s", s.duration_s);
  r.get("physics_step_s", s.physics_step_s);
  r.get("truth_rate_hz", s.truth_rate_hz);
  if (s.name.empty()) r.failAt("name", "must not be empty");
  if (!(s.duration_s > 0 && s.duration_s <= 86400)) r.failAt("duration_s", "must be in (0, 86400]");
  if (!(s.physics_step_s >= 0.0005 && s.physics_step_s <= 0.005)) r.failAt("physics_step_s", "must be in [0.0005, 0.005]");
  if (!(s.truth_rate_hz > 0 && s.truth_rate_hz <= 1000)) r.failAt("truth_rate_hz", "must be in (0, 1000]");
}

// A section kept raw for its owner's reader: the document's own node (marks kept), or a null
// node when absent.
YAML::Node rawSection(Reader& r, const std::string& key) {
  const YAML::Node n = r.child(key);
  return n.IsDefined() ? n : YAML::Node();
}

Scenario readScenario(const YAML::Node& root, const std::string& source) {
  Scenario s;
  s.source = source;
  Reader r(root, "", source);
  readTopLevel(r, s);
  readOrigin(r, s);
  readWaves(r, s);
  readCurrent(r, s);
  readWind(r, s);
  readBoat(r, s);
  readRoute(r, s);
  readImu(r, s);
  readGps(r, s);
  readOutage(r, s);
  readCamera(r, s);
  // Raw, with their marks (no YAML::Clone): their owners' readers name the true line.
  s.scene.reset(rawSection(r, "scene"));
  s.estimator.reset(rawSection(r, "estimator"));
  r.finish();
  try {
    checkMessageBudget(s);
  } catch (const std::invalid_argument& e) {
    r.failAt("duration_s", std::string(e.what()).substr(12));
  }
  return s;
}

}  // namespace

Scenario parseScenario(const YAML::Node& root, const std::string& source) {
  try {
    return readScenario(root, source);
  } catch (const config::ConfigError& e) {
    throw ScenarioError(e.what());
  }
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
  // Cloned: the value's marks are lines of the override text, not of the file (no mark: the
  // reader names the enclosing section's line instead).
  chain.back()[parts.back()] = YAML::Clone(parsed);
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
