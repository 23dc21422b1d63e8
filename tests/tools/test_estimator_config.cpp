// The scenario's `estimator:` section: keys reach the options, unknown keys and wrong types are
// errors that name the dotted key, and the defaults survive an empty section.
#include <gtest/gtest.h>

#include "estimator_config.hpp"
#include "estimator_registry.hpp"
#include "report.hpp"

namespace tamar::tools {
namespace {

EstimatorConfig load(const std::string& yaml) { return loadEstimatorConfig(YAML::Load(yaml), "s.yaml"); }

std::string errorOf(const std::string& yaml) {
  try {
    load(yaml);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(EstimatorConfig, EmptySectionKeepsTheDefaults) {
  const EstimatorConfig c = load("{}");
  const VoOptions d;
  EXPECT_EQ(c.paper.motion_prior_sigma_m, d.motion_prior_sigma_m);
  EXPECT_EQ(c.paper.tracker.max_features, d.tracker.max_features);
  EXPECT_EQ(c.paper.mlesac.cutoff_deg, d.mlesac.cutoff_deg);
  EXPECT_EQ(c.peers.tracker.max_features, peers::PeerOptions{}.tracker.max_features);
  EXPECT_NO_THROW(loadEstimatorConfig(YAML::Node(), "s.yaml"));
}

TEST(EstimatorConfig, NestedKeysReachTheirFields) {
  const EstimatorConfig c = load(
      "paper: {motion_prior_sigma_m: 0.05, refine: false, tracker: {max_features: 120}, "
      "mlesac: {cutoff_deg: 4, seed: 9}, refiner: {rotation_prior_sigma_rad: 0.001}}\n"
      "peers: {scale: sog, registration_window_s: 30, registration_time_constant_s: 7, tracker: {klt_window_px: 15, klt_reference_levels: 2, klt_reference_views: 5}, "
      "vo: {window_keyframes: 6, keyframe_weak_parallax_deg: 0.8, essential: {distance_thresh_baselines: 500}, bundle_adjustment: {huber_px: 2}}}");
  EXPECT_DOUBLE_EQ(c.paper.motion_prior_sigma_m, 0.05);
  EXPECT_FALSE(c.paper.refine);
  EXPECT_EQ(c.paper.tracker.max_features, 120);
  EXPECT_DOUBLE_EQ(c.paper.mlesac.cutoff_deg, 4.0);
  EXPECT_EQ(c.paper.mlesac.seed, 9U);
  EXPECT_DOUBLE_EQ(c.paper.refiner.rotation_prior_sigma_rad, 0.001);
  EXPECT_EQ(c.peers.scale, peers::PeerScale::kSog);
  EXPECT_DOUBLE_EQ(c.peers.registration_window_s, 30.0);
  EXPECT_DOUBLE_EQ(c.peers.registration_time_constant_s, 7.0);
  EXPECT_DOUBLE_EQ(load("peers: {}").peers.registration_time_constant_s, 3.0);
  EXPECT_EQ(c.peers.vo.window_keyframes, 6);
  EXPECT_DOUBLE_EQ(c.peers.vo.essential.distance_thresh_baselines, 500.0);
  EXPECT_DOUBLE_EQ(c.peers.vo.bundle_adjustment.huber_px, 2.0);
  EXPECT_EQ(c.peers.tracker.klt_window_px, 15);
  EXPECT_EQ(c.peers.tracker.klt_reference_levels, 2);
  EXPECT_EQ(c.peers.tracker.klt_reference_views, 5);
  EXPECT_DOUBLE_EQ(c.peers.vo.keyframe_weak_parallax_deg, 0.8);
  EXPECT_EQ(load("peers: {}").peers.tracker.klt_reference_views, 3);
  EXPECT_EQ(load("peers: {}").peers.tracker.klt_reference_levels, 0);  // the map estimators: the finest level
  EXPECT_EQ(c.paper.tracker.klt_window_px, TrackerOptions{}.klt_window_px);  // sections stay apart
}

TEST(EstimatorConfig, TamarKeysReachTheirFields) {
  const EstimatorConfig c = load(
      "tamar: {position_prior_sigma_m: 0.3, gyro_noise_rad_per_sqrt_s: 1e-6, gyro_bias_sigma_radps: 2e-4, "
      "registration_window_s: 8, vo: {window_keyframes: 10, covisible_keyframes: 5, far_points: false, bundle_adjustment: {fixed_keyframes: 3}}}");
  EXPECT_DOUBLE_EQ(c.tamar.vo.position_prior_sigma_m, 0.3);
  EXPECT_DOUBLE_EQ(c.tamar.registration_window_s, 8.0);
  EXPECT_EQ(c.tamar.vo.covisible_keyframes, 5);
  EXPECT_FALSE(c.tamar.vo.far_points);
  EXPECT_TRUE(load("tamar: {}").tamar.vo.far_points);
  EXPECT_DOUBLE_EQ(c.tamar.vo.bundle_adjustment.gyro_noise_rad_per_sqrt_s, 1e-6);
  EXPECT_DOUBLE_EQ(c.tamar.vo.bundle_adjustment.gyro_bias_sigma_radps, 2e-4);
  EXPECT_EQ(c.tamar.vo.window_keyframes, 10);
  EXPECT_EQ(c.tamar.vo.bundle_adjustment.fixed_keyframes, 3);
  const EstimatorConfig d = load("tamar: {}");  // tamar's own defaults: 4 of 12 held, the gyro-bias state off
  EXPECT_EQ(d.tamar.vo.window_keyframes, 12);
  EXPECT_EQ(d.tamar.vo.bundle_adjustment.fixed_keyframes, 4);
  EXPECT_EQ(d.tamar.vo.bundle_adjustment.gyro_noise_rad_per_sqrt_s, 0.0);
  EXPECT_NE(errorOf("tamar: {gyro_bias_sigma_radps: 0}").find("gyro_bias_sigma_radps"), std::string::npos);
  EXPECT_NE(errorOf("tamar: {registration_window_s: 0}").find("registration_window_s"), std::string::npos);
  EXPECT_NE(errorOf("tamar: {vo: {covisible_keyframes: -1}}").find("covisible_keyframes"), std::string::npos);
}

TEST(EstimatorConfig, UnknownKeysAndWrongTypesNameTheDottedKey) {
  EXPECT_NE(errorOf("paper: {motion_prior: 1}").find("estimator.paper.motion_prior"), std::string::npos);
  EXPECT_NE(errorOf("paper: {motion_prior: 1}").find("motion_prior_sigma_m"), std::string::npos);  // known keys listed
  EXPECT_NE(errorOf("paper: {tracker: {max_feature: 1}}").find("did you mean 'estimator.paper.tracker.max_features'"),
            std::string::npos);
  EXPECT_NE(errorOf("paper: {tracker: {max_feature: 1}}").find("estimator.paper.tracker.max_feature"),
            std::string::npos);
  EXPECT_NE(errorOf("orbslam: {}").find("estimator.orbslam"), std::string::npos);
  EXPECT_NE(errorOf("paper: {refine: maybe}").find("wrong type"), std::string::npos);
  EXPECT_NE(errorOf("paper: 3").find("must be a mapping"), std::string::npos);
  EXPECT_NE(errorOf("min_inliers: 5").find("estimator.min_inliers"), std::string::npos);
  EXPECT_EQ(errorOf("paper: {min_inliers: 5}"), "");
  EXPECT_NE(errorOf("peers: {scale: gps}").find("estimator.peers.scale"), std::string::npos);
  EXPECT_NE(errorOf("peers: {vo: {window: 3}}").find("estimator.peers.vo.window"), std::string::npos);
  EXPECT_NE(errorOf("peers: {gps_timeout_s: 2}").find("estimator.peers.gps_timeout_s"), std::string::npos);  // the front end is ours
}

TEST(EstimatorConfig, ValuesAreValidatedWithTheFileNamed) {
  const std::string e = errorOf("paper: {motion_prior_sigma_m: -1}");
  EXPECT_NE(e.find("s.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("estimator.paper"), std::string::npos) << e;
}

TEST(EstimatorRegistry, EveryEntryMakesTheEstimatorOfItsNameAndTheReportKeepsItsOrder) {
  EstimatorConfig config;
  sharePaperFrontEnd(config);
  for (const auto& e : estimatorRegistry()) {
    const auto odometry = makeEstimator(e.name, config);
    EXPECT_EQ(odometry->name(), e.name);  // metrics.json and NAME.tum carry the estimator's own name
  }
  EXPECT_EQ(baselineEstimator(), "deadreckoning");
  EXPECT_EQ(orderedEstimators(std::vector<std::string>{"deadreckoning", "zeta", "opengv2pt", "paper", "tamar", "essential5pt"}),
            (std::vector<std::string>{"tamar", "paper", "essential5pt", "opengv2pt", "zeta", "deadreckoning"}));
  EXPECT_EQ(splitEstimatorList("paper,,deadreckoning,"), (std::vector<std::string>{"paper", "deadreckoning"}));
  try {
    makeEstimator("papr", config);
    ADD_FAILURE() << "an unknown name must throw";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("known: tamar, paper, essential5pt, opengv2pt, deadreckoning"), std::string::npos)
        << ex.what();
  }
}

}  // namespace
}  // namespace tamar::tools
