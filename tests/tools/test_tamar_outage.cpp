// `tamar` against dead reckoning in a short rendered outage of the tidal world (issue 14): the
// default route, a seed no other test uses, 30 s (about 110 m) without GPS. Dead reckoning freezes
// the last fixes' speed and crab while the stream and the wind change them; `tamar` must beat it
// against truth with what its camera sees, and its map must have tracked the outage.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tamar/test/process.hpp"

namespace {

namespace fs = std::filesystem;

TEST(TamarOutage, BeatsDeadReckoningAgainstTruthInTheTidalWorld) {
  const auto dir = fs::temp_directory_path() / ("tamar_test_outage_" + std::to_string(getpid()));
  fs::remove_all(dir);
  const auto r = tamar::test::runTamar("run halton_quay --seed 777 --set duration_s=50 --estimators tamar,deadreckoning "
                                       "--no-plots --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto m = nlohmann::json::parse(tamar::test::readFile((dir / "metrics.json").string()));
  const auto& t = m["estimators"]["tamar"];
  const auto& dr = m["estimators"]["deadreckoning"];
  const double outage_m = m["outage"]["distance_m"].get<double>();
  const double t_final = t["truth"]["final_m"].get<double>(), dr_final = dr["truth"]["final_m"].get<double>();
  RecordProperty("outage_m", std::to_string(outage_m));
  RecordProperty("tamar_final_m", std::to_string(t_final));
  RecordProperty("deadreckoning_final_m", std::to_string(dr_final));
  std::printf("outage %.1f m: tamar %.2f m, dead reckoning %.2f m against truth\n", outage_m, t_final, dr_final);
  EXPECT_GT(outage_m, 80.0);                      // the outage the test is about
  EXPECT_GT(dr_final, 0.05 * outage_m);           // the world changed: freezing it costs
  EXPECT_LT(t_final, 0.5 * dr_final);             // measured 2.3 m against 13.6 m (seeds 778, 779: 6.3/26.8, 3.2/20.8)
  EXPECT_LT(t["truth"]["rmse_m"].get<double>(), dr["truth"]["rmse_m"].get<double>());
  const auto& info = t["information"];
  EXPECT_GE(info["outage_frames_from_map"].get<double>(), 0.9 * info["outage_frames"].get<double>()) << info.dump();
  EXPECT_GT(info["along_images_share"].get<double>(), 0.5) << info.dump();  // the images carried it
  fs::remove_all(dir);
}

}  // namespace
