// Every strict reader names the file and the TRUE line of an error, whichever owner reads the
// section: an unknown key on line 9 of a scenario is reported at line 9 at the top level, in its
// `scene:` section (read by the renderer's loader, through tools::estuaryFor as `tamar run` does)
// and in its `estimator:` section (read by tools' estimator loader). The sections are kept with
// their marks (no YAML::Clone), so neither says line 1.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "estimator_config.hpp"
#include "scenario_setup.hpp"
#include "tamar/sim/scenario.hpp"

namespace tamar::tools {
namespace {

// Lines 1-4 of every test scenario; the section under test starts on line 5.
const char* const kHead =
    "name: lines\n"                            // 1
    "duration_s: 10\n"                         // 2
    "route:\n"                                 // 3
    "  waypoints_enu_m: [[0, 0], [100, 0]]\n";  // 4

std::filesystem::path writeScenario(const std::string& name, const std::string& tail) {
  const auto p = std::filesystem::temp_directory_path() / ("tamar_test_config_lines_" + name + ".yaml");
  std::ofstream(p) << kHead << tail;
  return p;
}

template <typename F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

TEST(ConfigLines, UnknownTopLevelKeyOnLine9IsReportedAtLine9) {
  const auto p = writeScenario("top", "seed: 3\nphysics_step_s: 0.002\n# a comment\n\nduration: 12\n");
  const std::string e = errorOf([&] { sim::loadScenario(p); });
  EXPECT_NE(e.find(p.string() + ":9: key 'duration': unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'duration_s'"), std::string::npos) << e;
}

TEST(ConfigLines, UnknownSceneKeyOnLine9IsReportedAtLine9) {
  const auto p = writeScenario("scene", "scene:\n  cloud_cover: 0.2\n  sun_elevation_deg: 30\n  # line 8\n  clould_cover: 0.3\n");
  const sim::Scenario s = sim::loadScenario(p);  // the section is raw here: its owner checks it
  const std::string e = errorOf([&] { estuaryFor(s); });
  EXPECT_NE(e.find(p.string() + ":9: key 'scene.clould_cover': unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'scene.cloud_cover'"), std::string::npos) << e;
  EXPECT_EQ(e.find(":1:"), std::string::npos) << e;
}

TEST(ConfigLines, UnknownEstimatorKeyOnLine9IsReportedAtLine9) {
  const auto p = writeScenario("estimator",
                               "estimator:\n  paper:\n    min_inliers: 12\n    tracker:\n      max_feature: 200\n");
  const sim::Scenario s = sim::loadScenario(p);
  const std::string e = errorOf([&] { loadEstimatorConfig(s.estimator, s.source); });
  EXPECT_NE(e.find(p.string() + ":9: key 'estimator.paper.tracker.max_feature': unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'estimator.paper.tracker.max_features'"), std::string::npos) << e;
}

TEST(ConfigLines, AnOverridesKeyNamesTheLineOfItsSectionNotALineOfTheOverride) {
  const auto p = writeScenario("override", "scene:\n  cloud_cover: 0.2\n");
  const sim::Scenario s = sim::loadScenario(p, {"scene.clould_cover=0.3"});
  const std::string e = errorOf([&] { estuaryFor(s); });
  // The key came from --set (no line of its own): the scene section's first line (6) is named.
  EXPECT_NE(e.find(p.string() + ":6 + overrides: key 'scene.clould_cover': unknown key"), std::string::npos) << e;
}

TEST(ConfigLines, OutOfRangeValuesInTheSectionsNameTheirLine) {
  const auto scene = writeScenario("scene_range", "scene:\n  cloud_cover: 0.2\n  # line 7\n  # line 8\n  sun_elevation_deg: -4\n");
  const std::string e = errorOf([&] { estuaryFor(sim::loadScenario(scene)); });
  EXPECT_NE(e.find(scene.string() + ":9: key 'scene.sun_elevation_deg': must be in (0, 90]"), std::string::npos) << e;
  const auto est = writeScenario("estimator_range", "estimator:\n  paper:\n    refine: true\n    # line 8\n    min_inliers: -3\n");
  const sim::Scenario s = sim::loadScenario(est);
  const std::string f = errorOf([&] { loadEstimatorConfig(s.estimator, s.source); });
  EXPECT_NE(f.find(est.string() + ":9: key 'estimator.paper.min_inliers'"), std::string::npos) << f;
}

}  // namespace
}  // namespace tamar::tools
