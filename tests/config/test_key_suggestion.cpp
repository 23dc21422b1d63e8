// The unknown-key hint every strict YAML reader shares: the nearest known key and the whole list;
// config::Reader (every strict reader: scenario, scene:, estimator:) adds it to unknown keys.
#include <gtest/gtest.h>

#include "tamar/config/key_suggestion.hpp"

namespace {

using tamar::config::nearestKey;
using tamar::config::unknownKeyHint;

TEST(KeySuggestion, NearestKeyByEditDistanceOrContainment) {
  const std::vector<std::string> known = {"significant_height_m", "peak_period_s", "spectrum", "direction_deg"};
  EXPECT_EQ(nearestKey("spectrom", known), "spectrum");
  EXPECT_EQ(nearestKey("Spectrum", known), "spectrum");       // case does not matter
  EXPECT_EQ(nearestKey("peak_period", known), "peak_period_s");  // a key without its unit
  EXPECT_EQ(nearestKey("height", known), "significant_height_m");
  EXPECT_EQ(nearestKey("zzz", known), "");                    // nothing close: no guess
  EXPECT_EQ(tamar::config::editDistance("kitten", "sitting"), 3u);
}

TEST(KeySuggestion, HintNamesTheSectionAndListsEveryKey) {
  const auto h = unknownKeyHint("rate", {"rate_hz", "offset_s"}, "imu");
  EXPECT_EQ(h, " (did you mean 'imu.rate_hz'? known: offset_s, rate_hz)");
  EXPECT_EQ(unknownKeyHint("qqqq", {"b", "a"}), " (known: a, b)");
}

}  // namespace
