// Feature tracking on the renderer-free synthetic plane sequence and on real static EuRoC frames.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "tamar/estimator/epipolar.hpp"
#include "tamar/estimator/feature_tracker.hpp"
#include "tamar/synthetic/plane_sequence.hpp"
#include "tamar/test/data.hpp"

namespace tamar {
namespace {

synthetic::PlaneSequence shortSequence(double duration_s = 1.5) {
  synthetic::PlaneSequenceOptions o;
  o.duration_s = duration_s;
  o.seed = 4;
  return synthetic::makePlaneSequence(o);
}

TEST(Tracker, TracksAgreeWithTheTrueEpipolarGeometry) {
  const auto seq = shortSequence();
  FeatureTracker tracker(seq.camera);
  std::vector<double> angles;
  std::size_t min_tracks = 100000;
  for (std::size_t f = 0; f < seq.frames.size(); ++f) {
    std::optional<Eigen::Matrix3d> R_cur_prev;
    if (f > 0) R_cur_prev = seq.R_world_cam[f].transpose() * seq.R_world_cam[f - 1];
    const auto& tracks = tracker.track(seq.frames[f].image, R_cur_prev);
    if (f >= 5) min_tracks = std::min(min_tracks, tracks.size());
    for (const auto& t : tracks) {
      ASSERT_LT(t.age, 5);  // a track lives at most 5 frames, home view included
      ASSERT_EQ(static_cast<std::int64_t>(f) - t.home_frame, t.age);
      if (t.age == 0) continue;
      const auto h = static_cast<std::size_t>(t.home_frame);
      const Eigen::Matrix3d R_hc = seq.R_world_cam[h].transpose() * seq.R_world_cam[f];
      const Eigen::Vector3d b = seq.R_world_cam[h].transpose() * (seq.p_cam_in_world[f] - seq.p_cam_in_world[h]);
      angles.push_back(std::acos(std::clamp(epipolarPlaneCosine(t.m_home, R_hc, t.m_cur, b), -1.0, 1.0)) * 180.0 / M_PI);
    }
  }
  std::sort(angles.begin(), angles.end());
  const double p50 = angles[angles.size() / 2], p95 = angles[angles.size() * 95 / 100];
  std::printf("tracker: %zu track observations, epipolar misalignment median %.3f deg, p95 %.3f deg, min tracks %zu\n",
              angles.size(), p50, p95, min_tracks);
  EXPECT_GE(min_tracks, 250u);
  EXPECT_LT(p50, 0.1);
  EXPECT_LT(p95, 0.5);
}

// Long tracks, with and without refinement from a reference view every 10 frames: the refined
// tracks must be taken from the reference (most of them), and stay on the true epipolar geometry
// from their home view at least as well as frame-to-frame KLT alone.
struct LongTrackFigures {
  double p50_deg = 0.0, p95_deg = 0.0;
  int refined = 0, disagreed = 0;
  int max_reference_age = 0;  ///< frames between a track's reference view and the frame it is refined in
  std::size_t observations = 0;
};
LongTrackFigures longTracks(int reference_frames, bool reference_replaces_fb = false, int reference_levels = -1,
                            int reference_views = 1) {
  const auto seq = shortSequence(3.0);
  TrackerOptions o;
  o.max_track_frames = 400;
  o.klt_reference_frames = reference_frames;
  o.reference_replaces_fb = reference_replaces_fb;
  o.klt_reference_levels = reference_levels;
  o.klt_reference_views = reference_views;
  FeatureTracker tracker(seq.camera, o);
  LongTrackFigures fig;
  std::vector<double> angles;
  for (std::size_t f = 0; f < seq.frames.size(); ++f) {
    std::optional<Eigen::Matrix3d> R_cur_prev;
    if (f > 0) R_cur_prev = seq.R_world_cam[f].transpose() * seq.R_world_cam[f - 1];
    const auto& tracks = tracker.track(seq.frames[f].image, R_cur_prev);
    fig.refined += tracker.stats().refined;
    fig.disagreed += tracker.stats().ref_disagreed;
    for (const auto& t : tracks) {
      if (reference_frames > 0 && t.ref_frame >= 0) fig.max_reference_age = std::max(fig.max_reference_age, static_cast<int>(f) - static_cast<int>(t.ref_frame));
      if (t.age < 15) continue;  // old enough to have drifted
      const auto h = static_cast<std::size_t>(t.home_frame);
      const Eigen::Matrix3d R_hc = seq.R_world_cam[h].transpose() * seq.R_world_cam[f];
      const Eigen::Vector3d b = seq.R_world_cam[h].transpose() * (seq.p_cam_in_world[f] - seq.p_cam_in_world[h]);
      angles.push_back(std::acos(std::clamp(epipolarPlaneCosine(t.m_home, R_hc, t.m_cur, b), -1.0, 1.0)) * 180.0 / M_PI);
    }
  }
  std::sort(angles.begin(), angles.end());
  fig.observations = angles.size();
  if (!angles.empty()) {
    fig.p50_deg = angles[angles.size() / 2];
    fig.p95_deg = angles[angles.size() * 95 / 100];
  }
  std::printf("reference every %d frames%s, levels %d, %d views held: %zu old-track observations, epipolar median %.4f deg, "
              "p95 %.4f deg, refined %d, disagreed %d, oldest reference %d frames\n",
              reference_frames, reference_replaces_fb ? " (in place of the backward check)" : "", reference_levels,
              reference_views, fig.observations, fig.p50_deg, fig.p95_deg, fig.refined, fig.disagreed, fig.max_reference_age);
  return fig;
}

TEST(Tracker, ReferenceViewRefinesLongTracksWithoutLeavingTheGeometry) {
  const LongTrackFigures off = longTracks(0), ref = longTracks(10);
  EXPECT_EQ(off.refined + off.disagreed, 0);
  ASSERT_GT(ref.observations, 1000u);
  EXPECT_GT(ref.refined, 10 * ref.disagreed) << "the reference view's answers are mostly taken";
  EXPECT_LT(ref.p50_deg, 0.1);
  EXPECT_LT(ref.p95_deg, 0.5);
  EXPECT_LE(ref.p95_deg, 1.2 * off.p95_deg) << "refinement must not move tracks off their geometry";
  // The reference view as the outlier check of the tracks it holds (the backward pass for the others).
  const LongTrackFigures alone = longTracks(10, true);
  ASSERT_GT(alone.observations, 1000u);
  EXPECT_LT(alone.p95_deg, 0.5);
  EXPECT_LE(alone.p95_deg, 1.2 * off.p95_deg);
  // The reference pass on the finest level alone (seeded by the frame-to-frame answer), for a
  // quarter of that pass's work: measured p95 0.021 deg against 0.011 with every level (it drops
  // fewer tracks: 81 disagreements against 109) and 0.164 without the reference view.
  const LongTrackFigures fine = longTracks(10, true, 0);
  ASSERT_GT(fine.observations, 1000u);
  EXPECT_LT(fine.p95_deg, 0.25 * off.p95_deg);
  EXPECT_GT(fine.refined, 10 * fine.disagreed);
  // Three views held: a track is measured against the first view it was given for up to 30
  // frames, so the frame-to-frame lag is handed on at every third renewal only. Measured p95
  // 0.0124 deg against 0.0205 with the newest view alone.
  const LongTrackFigures held = longTracks(10, true, 0, 3);
  ASSERT_GT(held.observations, 1000u);
  EXPECT_LT(fine.max_reference_age, 10);
  EXPECT_GE(held.max_reference_age, 20);
  EXPECT_LT(held.max_reference_age, 30);
  EXPECT_LT(held.p95_deg, 0.8 * fine.p95_deg);
  EXPECT_GT(held.refined, 10 * held.disagreed);
  TrackerOptions bad;
  bad.klt_reference_frames = -1;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = TrackerOptions{};
  bad.klt_reference_levels = bad.klt_pyramid_levels + 1;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad.klt_reference_levels = -2;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = TrackerOptions{};
  bad.klt_reference_views = 0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(Tracker, MaskKeepsFeaturesOffMaskedRegions) {
  const auto seq = shortSequence(0.5);
  cv::Mat mask(seq.camera.height_px, seq.camera.width_px, CV_8UC1, cv::Scalar(255));
  mask.rowRange(300, 600).setTo(0);  // "water": the lower half
  FeatureTracker tracker(seq.camera);
  for (std::size_t f = 0; f < 8; ++f) {
    const auto& tracks = tracker.track(seq.frames[f].image, std::nullopt, mask);
    ASSERT_FALSE(tracks.empty());
    for (const auto& t : tracks) EXPECT_LT(t.px_cur.y(), 300.0);
  }
}

TEST(Tracker, FeaturesSpreadOverTheGrid) {
  const auto seq = shortSequence(0.1);
  FeatureTracker tracker(seq.camera);
  const auto& tracks = tracker.track(seq.frames[0].image, std::nullopt);
  std::vector<int> cells(48, 0);
  for (const auto& t : tracks) ++cells[static_cast<std::size_t>(static_cast<int>(t.px_cur.y() / 100) * 8 + static_cast<int>(t.px_cur.x() / 100))];
  const int occupied = static_cast<int>(std::count_if(cells.begin(), cells.end(), [](int c) { return c > 0; }));
  EXPECT_GE(occupied, 44);
  EXPECT_LE(*std::max_element(cells.begin(), cells.end()), 7);  // the per-cell cap: ceil(300 / 48)
}

TEST(Tracker, RejectsWrongImages) {
  FeatureTracker tracker(flea3Default());
  EXPECT_THROW(tracker.track(cv::Mat(), std::nullopt), std::invalid_argument);
  EXPECT_THROW(tracker.track(cv::Mat(480, 752, CV_8UC1, cv::Scalar(0)), std::nullopt), std::invalid_argument);
  EXPECT_THROW(tracker.track(cv::Mat(600, 800, CV_8UC3, cv::Scalar(0)), std::nullopt), std::invalid_argument);
  TrackerOptions bad;
  bad.max_track_frames = 1;
  EXPECT_THROW(FeatureTracker(flea3Default(), bad), std::invalid_argument);
}

/// EuRoC cam0 intrinsics, copied from euroc-micro-static/mav0/cam0/sensor.yaml.
PinholeRadtan eurocCam0() {
  PinholeRadtan c;
  c.width_px = 752;
  c.height_px = 480;
  c.fx_px = 458.654;
  c.fy_px = 457.296;
  c.cx_px = 367.215;
  c.cy_px = 248.375;
  c.k1 = -0.28340811;
  c.k2 = 0.07395907;
  c.p1 = 0.00019359;
  c.p2 = 1.76187114e-05;
  return c;
}

TEST(Tracker, RealStaticFramesShowNoFalseMotion) {
  TAMAR_REQUIRE_DATA(dir, "euroc-micro-static/mav0/cam0");
  std::ifstream csv(dir / "data.csv");
  ASSERT_TRUE(csv) << dir / "data.csv";
  std::string line;
  std::vector<std::string> files;
  while (std::getline(csv, line)) {
    if (line.empty() || line[0] == '#') continue;
    files.push_back(line.substr(line.find(',') + 1));
    while (!files.back().empty() && (files.back().back() == '\r' || files.back().back() == ' ')) files.back().pop_back();
  }
  ASSERT_GE(files.size(), 90u);
  FeatureTracker tracker(eurocCam0());
  std::vector<double> disp;
  for (const auto& f : files) {
    const cv::Mat img = cv::imread((dir / "data" / f).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << f;
    for (const auto& t : tracker.track(img, Eigen::Matrix3d::Identity()))
      if (t.age > 0) disp.push_back((t.px_cur - t.px_home).norm());
  }
  std::sort(disp.begin(), disp.end());
  const double p50 = disp[disp.size() / 2], p95 = disp[disp.size() * 95 / 100];
  std::printf("real static frames: %zu observations, home-to-current displacement median %.3f px, p95 %.3f px\n",
              disp.size(), p50, p95);
  // The vehicle drifts ~2 cm and sways slightly over 4.7 s: at most a few pixels over a track's
  // 4-frame life (0.2 s).
  EXPECT_GT(disp.size(), 5000u);
  EXPECT_LT(p50, 1.0);
  EXPECT_LT(p95, 3.0);
}

}  // namespace
}  // namespace tamar

namespace tamar {
namespace {

// goodFeaturesInMask computes Shi-Tomasi over the mask's bounding box only; it must give exactly
// the corners (and order) of cv::goodFeaturesToTrack over the whole image with the same mask:
// masks like the water mask (a horizon, tilted), the tracker's circles around live tracks, a
// small window, one at the image's edge, and one that keeps nothing.
TEST(GoodFeaturesInMask, AreTheWholeImagesCornersInTheSameOrder) {
  cv::Mat noise(300, 400, CV_8UC1);
  cv::RNG rng(12345);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat image;
  cv::GaussianBlur(noise, image, cv::Size(0, 0), 1.5);
  std::vector<cv::Mat> masks;
  for (int k = 0; k < 6; ++k) {  // tilted horizons with the tracker's circles
    cv::Mat m(image.size(), CV_8UC1, cv::Scalar(0));
    const int y0 = 100 + 20 * k, y1 = 160 - 15 * k;
    const std::vector<cv::Point> sky{{0, 0}, {399, 0}, {399, y1}, {0, y0}};
    cv::fillConvexPoly(m, sky, cv::Scalar(255));
    m.rowRange(0, 4).setTo(0);
    m.colRange(0, 4).setTo(0);
    m.colRange(396, 400).setTo(0);
    for (int c = 0; c < 40; ++c) cv::circle(m, {rng.uniform(0, 400), rng.uniform(0, 200)}, 6, cv::Scalar(0), -1);
    masks.push_back(m);
  }
  cv::Mat window(image.size(), CV_8UC1, cv::Scalar(0));
  window(cv::Rect(150, 90, 60, 40)).setTo(255);
  masks.push_back(window);
  cv::Mat edge(image.size(), CV_8UC1, cv::Scalar(0));
  edge(cv::Rect(0, 250, 120, 50)).setTo(255);
  masks.push_back(edge);
  masks.push_back(cv::Mat(image.size(), CV_8UC1, cv::Scalar(0)));
  masks.push_back(cv::Mat());
  int compared = 0;
  for (std::size_t i = 0; i < masks.size(); ++i)
    for (const int max_corners : {64, 400})
      for (const int block : {3, 5}) {
        std::vector<cv::Point2f> whole, ours;
        cv::goodFeaturesToTrack(image, whole, max_corners, 0.01, 6.0, masks[i], block, false);
        goodFeaturesInMask(image, ours, max_corners, 0.01, 6.0, masks[i], block);
        ASSERT_EQ(ours.size(), whole.size()) << "mask " << i << ", " << max_corners << " corners, block " << block;
        for (std::size_t c = 0; c < whole.size(); ++c) {
          EXPECT_EQ(ours[c], whole[c]) << "mask " << i << " corner " << c;
          ++compared;
        }
      }
  EXPECT_GT(compared, 2000);
}

}  // namespace
}  // namespace tamar
