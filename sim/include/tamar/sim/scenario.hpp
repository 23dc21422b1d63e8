// Scenario files (YAML): one validated options struct per part. Unknown keys and out-of-range
// values are rejected with the file, line, key and reason. The `scene:` and `estimator:`
// sections are kept raw for their owners' loaders. Every key and default: docs/scenarios.md.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tamar/sim/boat.hpp"
#include "tamar/wire/geodesy.hpp"
#include "tamar/sim/sensors.hpp"
#include "tamar/sim/wave_field.hpp"
#include "tamar/sim/world.hpp"

namespace tamar::sim {

struct Scenario {
  std::string name = "unnamed";
  std::string description;
  std::string source = "<defaults>";  ///< file it came from (for messages)
  std::uint64_t seed = 1;
  double duration_s = 60.0;
  double physics_step_s = 0.002;
  double truth_rate_hz = 100.0;
  wire::GeodeticPoint origin{50.4975, -4.2096, 60.0};
  WaveOptions waves;
  CurrentOptions current;  ///< tidal stream (default: still water)
  WindOptions wind;        ///< (default: calm)
  BoatOptions boat;
  RouteOptions route;
  ImuOptions imu;
  GpsOptions gps;
  OutageOptions outage;
  CameraOptions camera;
  YAML::Node scene;      ///< raw: validated by scenes::SceneOptions
  YAML::Node estimator;  ///< raw: validated by the estimator's loader
  void validate() const;  ///< every part; throws std::invalid_argument naming the key
};

/// Most messages one stream (truth, IMU, GPS, camera) may carry over a run: rate x duration.
constexpr double kMaxMessagesPerStream = 5e7;
/// Throws std::invalid_argument ("duration_s: ...") when a stream would exceed it.
void checkMessageBudget(const Scenario& s);

/// Error in a scenario file: what() reads "<file>:<line>: key '<dotted.key>': <reason>".
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses and validates a scenario document; `source` names it in messages.
Scenario parseScenario(const YAML::Node& root, const std::string& source);
/// Loads a file (throws ScenarioError for a missing file, bad YAML, unknown keys, bad values).
Scenario loadScenario(const std::filesystem::path& path);
/// The document of a file with "dotted.key=value" overrides applied in order, before parsing
/// (throws ScenarioError for a missing file, bad YAML or a malformed override).
YAML::Node loadScenarioDocument(const std::filesystem::path& path, const std::vector<std::string>& overrides);
/// Loads a file, applies "dotted.key=value" overrides in order, then parses and validates.
Scenario loadScenario(const std::filesystem::path& path, const std::vector<std::string>& overrides);
/// Sets one "dotted.key=value" in a scenario document (value parsed as YAML: numbers, strings,
/// [lists]). Unknown keys are caught by parseScenario; a malformed assignment throws ScenarioError.
void applyOverride(YAML::Node& root, const std::string& assignment);

/// The folder of built-in scenarios (scenes/scenarios in the source tree, or $TAMAR_SCENARIOS).
std::filesystem::path builtinScenarioDir();
/// A built-in scenario by name ("halton_quay", ...): its path, or ScenarioError listing the names.
std::filesystem::path builtinScenarioPath(const std::string& name);
constexpr const char* kDefaultScenario = "halton_quay";

}  // namespace tamar::sim
