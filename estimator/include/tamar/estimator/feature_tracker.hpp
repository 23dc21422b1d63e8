// Feature tracking (paper section III): Shi-Tomasi corners spread over an image grid with a
// minimum distance, pyramidal Lucas-Kanade with a forward-backward check, new features every
// frame, each track living at most `max_track_frames` frames; the home view of a track is the
// frame of its detection. The gyro rotation seeds KLT (cv::OPTFLOW_USE_INITIAL_FLOW): a feature at
// infinity moves by the rotation alone, so the prediction is exact for the distant shore.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <vector>

#include "tamar/estimator/camera_model.hpp"

namespace tamar {

struct TrackerOptions {
  int max_features = 300;        ///< tracks alive after each frame (target)
  int max_track_frames = 5;      ///< frames a track lives, home view included (paper: 5)
  int grid_cols = 8, grid_rows = 6;  ///< detection grid; each cell holds at most its share
  double min_distance_px = 12.0; ///< between corners (new and old)
  double quality_level = 0.01;   ///< Shi-Tomasi, relative to the best corner
  int block_size = 5;
  int klt_window_px = 21;
  int klt_pyramid_levels = 3;
  int klt_max_iterations = 20;
  double klt_epsilon = 0.03;
  double fb_max_error_px = 1.0;  ///< forward-backward check
  double border_px = 8.0;        ///< tracks closer than this to the edge are dropped
  bool use_gyro_prediction = true;
  /// Detect on the half-resolution pyramid level (KLT's own level 1) and scale by 2: Shi-Tomasi
  /// on the full 800x600 image costs several KLT calls; the track follows whatever point it
  /// starts from, so sub-pixel corner placement is not needed.
  bool detect_half_resolution = true;
  /// 0: off. N > 0: frame-to-frame KLT accumulates a drift, so every N frames the image is kept
  /// as a reference view with each live track's position in it, and each following frame's
  /// result is refined by KLT from that reference (kept where within fb_max_error_px of it).
  int klt_reference_frames = 0;
  /// With klt_reference_frames: a track the reference view holds is checked by it alone (a
  /// disagreement of more than fb_max_error_px drops it), and the backward pass runs only on the
  /// others, which saves most of that pass.
  bool reference_replaces_fb = false;
  /// With klt_reference_frames: the pyramid levels the reference pass climbs (-1: as
  /// klt_pyramid_levels). It starts from the frame-to-frame answer, which is within a pixel or so,
  /// so the coarse levels, each as dear as the finest (the same window), find nothing to correct.
  int klt_reference_levels = -1;
  /// With klt_reference_frames: how many reference views are held (1: the newest only). A track
  /// stays with the first view it was given for as long as that view is held, so its position is
  /// measured against one image for up to klt_reference_frames x this many frames and the
  /// frame-to-frame lag is not handed on at each renewal (only tracks whose view was dropped, and
  /// new ones, take the new view).
  int klt_reference_views = 1;

  void validate() const;  ///< throws std::invalid_argument naming the field
  bool operator==(const TrackerOptions&) const = default;
};

/// One live track after the current frame.
struct Track {
  std::uint64_t id = 0;
  std::int64_t home_frame = 0;   ///< frame index of detection (its home view)
  int age = 0;                   ///< frames since detection: 0 = detected in this frame
  Eigen::Vector2d px_home = Eigen::Vector2d::Zero();
  Eigen::Vector2d px_cur = Eigen::Vector2d::Zero();
  Eigen::Vector3d m_home = Eigen::Vector3d::UnitZ();  ///< undistorted normalised projection
  Eigen::Vector3d m_cur = Eigen::Vector3d::UnitZ();
  std::int64_t ref_frame = -1;  ///< klt_reference_frames: the reference view holding px_ref (-1: none)
  Eigen::Vector2d px_ref = Eigen::Vector2d::Zero();
};

struct TrackerStats {
  int tracked = 0;        ///< survived KLT + forward-backward this frame
  int lost_klt = 0;       ///< KLT status 0, out of image or masked
  int lost_fb = 0;        ///< failed the forward-backward check
  int retired = 0;        ///< reached max_track_frames
  int refined = 0;        ///< klt_reference_frames: moved to the reference view's answer
  int ref_disagreed = 0;  ///< klt_reference_frames: the reference's answer was too far, not taken
  int detected = 0;       ///< new corners this frame
};

/// cv::goodFeaturesToTrack (Shi-Tomasi, no Harris) over only the rows and columns the mask keeps,
/// plus a margin: the same corners, in the same order, as over the whole image. Shi-Tomasi's
/// threshold is relative to the best corner *inside* the mask, the eigenvalues within the margin
/// are those of the whole image (the filters read real pixels beyond a submatrix's edge), and the
/// minimum-distance rule does not depend on where the image starts. On a side-looking camera the
/// water mask drops the lower half of the frame, which this does not compute.
void goodFeaturesInMask(const cv::Mat& image, std::vector<cv::Point2f>& corners, int max_corners, double quality_level,
                        double min_distance_px, const cv::Mat& mask, int block_size);

class FeatureTracker {
 public:
  FeatureTracker(PinholeRadtan camera, TrackerOptions options = {});

  /// Tracks into `image_grey` (CV_8UC1, the camera's size). `R_cur_prev` is the gyro rotation
  /// from the previous camera frame into this one (nullopt: no prediction). `mask` (CV_8UC1,
  /// 0 = ignore: water, sky, own hull) restricts detection and kills tracks that enter it.
  /// Throws std::invalid_argument on an image of the wrong type or size.
  const std::vector<Track>& track(const cv::Mat& image_grey, const std::optional<Eigen::Matrix3d>& R_cur_prev,
                                  const cv::Mat& mask = cv::Mat());

  const std::vector<Track>& tracks() const { return tracks_; }
  const TrackerStats& stats() const { return stats_; }
  std::int64_t frameIndex() const { return frame_index_; }
  const PinholeRadtan& camera() const { return camera_; }
  void reset();

 private:
  /// klt_reference_frames: a held reference view (own copy of its pyramid).
  struct ReferenceView {
    std::int64_t frame = -1;
    std::vector<cv::Mat> pyramid;
  };

  /// KLT forward (gyro-predicted) and backward: the tracks that survive both, moved to this frame.
  void followTracks(const std::vector<cv::Mat>& pyramid, const std::optional<Eigen::Matrix3d>& R_cur_prev,
                    const cv::Mat& mask);
  void detect(const cv::Mat& image, const cv::Mat& mask, const std::vector<cv::Mat>& pyramid);
  /// klt_reference_frames: the kept tracks refined by KLT from the reference view.
  void refineFromReference(const std::vector<cv::Mat>& pyramid);
  /// klt_reference_frames: every N frames, this frame becomes the reference view.
  void renewReference(const cv::Mat& image);
  /// reference_replaces_fb: this track is checked by its reference view, not the backward pass.
  bool referenceChecks(const Track& t) const;
  /// The held view of that frame, or nullptr.
  const ReferenceView* heldView(std::int64_t frame) const;
  /// The pyramid levels the reference pass climbs (klt_reference_levels; -1: klt_pyramid_levels).
  int referenceLevels() const;

  PinholeRadtan camera_;
  TrackerOptions options_;
  cv::Mat prev_image_;
  std::vector<cv::Mat> prev_pyramid_;
  std::vector<cv::Mat> spare_pyramid_;  ///< buffers for the next frame's pyramid
  std::deque<ReferenceView> refs_;  ///< oldest first, at most klt_reference_views
  std::vector<Track> tracks_;
  TrackerStats stats_;
  std::int64_t frame_index_ = -1;
  std::uint64_t next_id_ = 1;
};

}  // namespace tamar
