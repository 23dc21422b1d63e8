// The unknown-key hint every strict YAML reader shares: the nearest known key and the whole list;
// and the three readers (scenario, scene:, estimator:) use it.
#include <gtest/gtest.h>

#include "tamar/sim/key_suggestion.hpp"
#include "tamar/sim/scenario.hpp"

namespace {

using tamar::sim::nearestKey;
using tamar::sim::unknownKeyHint;

TEST(KeySuggestion, NearestKeyByEditDistanceOrContainment) {
  const std::vector<std::string> known = {"significant_height_m", "peak_period_s", "spectrum", "direction_deg"};
  EXPECT_EQ(nearestKey("spectrom", known), "spectrum");
  EXPECT_EQ(nearestKey("Spectrum", known), "spectrum");       // case does not matter
  EXPECT_EQ(nearestKey("peak_period", known), "peak_period_s");  // a key without its unit
  EXPECT_EQ(nearestKey("height", known), "significant_height_m");
  EXPECT_EQ(nearestKey("zzz", known), "");                    // nothing close: no guess
  EXPECT_EQ(tamar::sim::editDistance("kitten", "sitting"), 3u);
}

TEST(KeySuggestion, HintNamesTheSectionAndListsEveryKey) {
  const auto h = unknownKeyHint("rate", {"rate_hz", "offset_s"}, "imu");
  EXPECT_EQ(h, " (did you mean 'imu.rate_hz'? known: offset_s, rate_hz)");
  EXPECT_EQ(unknownKeyHint("qqqq", {"b", "a"}), " (known: a, b)");
}

TEST(KeySuggestion, ScenarioReaderSuggests) {
  try {
    tamar::sim::loadScenario(tamar::sim::builtinScenarioPath("halton_quay"), {"waves.spectrom=jonswap"});
    FAIL() << "an unknown key must be refused";
  } catch (const std::exception& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("did you mean 'waves.spectrum'"), std::string::npos) << m;
    EXPECT_NE(m.find("known: "), std::string::npos) << m;
  }
}

}  // namespace
