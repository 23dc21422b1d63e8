// FrameTracks shared by several estimators (issue 15: track once, estimate many): a second call
// for the same frame with the same attitude gives the very tracks of the first, and the tracks of a
// shared instance are those of one tracking alone; a second call with another attitude is refused.
#include <gtest/gtest.h>

#include <stdexcept>

#include "tamar/estimator/so3.hpp"
#include "tamar/peers/frame_tracks.hpp"
#include "tamar/synthetic/plane_sequence.hpp"

namespace tamar::peers {
namespace {

synthetic::PlaneSequence sequence() {
  synthetic::PlaneSequenceOptions o;
  o.duration_s = 1.0;
  o.seed = 31;
  return synthetic::makePlaneSequence(o);
}

TEST(FrameTracks, ASecondCallForTheFrameReusesItsTracksAndTheyAreThoseOfTrackingAlone) {
  const auto seq = sequence();
  const TrackerOptions tracker;
  FrameTracks shared(seq.camera, tracker, 1.5), alone(seq.camera, tracker, 1.5);
  std::size_t compared = 0;
  for (std::size_t f = 0; f < seq.frames.size(); ++f) {
    const std::optional<Eigen::Matrix3d> R = seq.R_world_cam[f];
    const FrameTracks::Tracked first = shared.track(seq.frames[f], R);
    ASSERT_NE(first.tracks, nullptr);
    EXPECT_FALSE(first.reused);
    EXPECT_GT(first.tracking_ms, 0.0);
    EXPECT_EQ(first.sparedMs(), 0.0);
    const FrameTracks::Tracked second = shared.track(seq.frames[f], R);
    EXPECT_EQ(second.tracks, first.tracks) << "frame " << f;
    EXPECT_TRUE(second.reused);
    EXPECT_EQ(second.sparedMs(), first.tracking_ms);  // what the second caller was spared

    const std::vector<Track>* own = alone.track(seq.frames[f], R).tracks;
    ASSERT_NE(own, nullptr);
    ASSERT_EQ(own->size(), first.tracks->size()) << "frame " << f;
    for (std::size_t i = 0; i < own->size(); ++i) {
      EXPECT_EQ((*own)[i].id, (*first.tracks)[i].id);
      EXPECT_EQ((*own)[i].px_cur, (*first.tracks)[i].px_cur);
      ++compared;
    }
  }
  EXPECT_GT(compared, 1000u);
}

TEST(FrameTracks, TheSameFrameWithAnotherAttitudeIsAWiringError) {
  const auto seq = sequence();
  FrameTracks shared(seq.camera, TrackerOptions{}, 1.5);
  ASSERT_NE(shared.track(seq.frames[0], seq.R_world_cam[0]).tracks, nullptr);
  const Eigen::Matrix3d other = seq.R_world_cam[0] * so3Exp(Eigen::Vector3d(0.0, 1e-6, 0.0));
  EXPECT_THROW(shared.track(seq.frames[0], other), std::logic_error);
  EXPECT_THROW(shared.track(seq.frames[0], std::nullopt), std::logic_error);
  // Another frame (even one stamped alike, as a corrupt stream might send) is tracked, not reused.
  CameraFrame again = seq.frames[1];
  again.t_ns = seq.frames[0].t_ns;
  again.image = seq.frames[1].image.clone();
  const FrameTracks::Tracked tracked = shared.track(again, seq.R_world_cam[1]);
  EXPECT_NE(tracked.tracks, nullptr);
  EXPECT_FALSE(tracked.reused);
}

TEST(FrameTracks, AnInvalidFrameIsRefusedForEveryCaller) {
  const auto seq = sequence();
  FrameTracks shared(seq.camera, TrackerOptions{}, 1.5);
  ASSERT_NE(shared.track(seq.frames[0], seq.R_world_cam[0]).tracks, nullptr);
  CameraFrame wrong = seq.frames[1];
  wrong.image = cv::Mat(100, 100, CV_8UC1, cv::Scalar(0));
  EXPECT_EQ(shared.track(wrong, seq.R_world_cam[1]).tracks, nullptr);
  const FrameTracks::Tracked again = shared.track(wrong, seq.R_world_cam[1]);
  EXPECT_EQ(again.tracks, nullptr);
  EXPECT_TRUE(again.reused);
  EXPECT_EQ(again.sparedMs(), 0.0);  // nothing was tracked: nothing to count for the second caller
  // The stream goes on.
  EXPECT_NE(shared.track(seq.frames[2], seq.R_world_cam[2]).tracks, nullptr);
}

TEST(FrameTracksKey, DiffersWhereTheTracksWould) {
  FrameTracksKey a, b;
  EXPECT_EQ(a, b);
  b.tracker.max_features = a.tracker.max_features + 1;
  EXPECT_NE(a, b);
  b = a;
  b.front_end.orientation.R_cam_imu = so3Exp(Eigen::Vector3d(0.0, 0.0, 1e-9));
  EXPECT_NE(a, b);
  b = a;
  b.water_mask_below_horizon_deg = 0.5;
  EXPECT_NE(a, b);
  b = a;
  b.camera.cx_px += 0.5;
  EXPECT_NE(a, b);
}

}  // namespace
}  // namespace tamar::peers
