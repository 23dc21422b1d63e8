#include "tamar/estimator/feature_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <stdexcept>
#include <string>

namespace tamar {

void TrackerOptions::validate() const {
  auto bad = [](const std::string& f, const std::string& why) {
    throw std::invalid_argument("TrackerOptions." + f + " " + why);
  };
  if (max_features < 8) bad("max_features", "must be >= 8");
  if (max_track_frames < 2) bad("max_track_frames", "must be >= 2 (a home view and one more)");
  if (grid_cols < 1 || grid_rows < 1) bad("grid_cols/grid_rows", "must be >= 1");
  if (!(min_distance_px >= 1.0)) bad("min_distance_px", "must be >= 1");
  if (!(quality_level > 0.0 && quality_level < 1.0)) bad("quality_level", "must be in (0, 1)");
  if (block_size < 3) bad("block_size", "must be >= 3");
  if (klt_window_px < 5 || klt_window_px % 2 == 0) bad("klt_window_px", "must be odd and >= 5");
  if (klt_pyramid_levels < 0 || klt_pyramid_levels > 6) bad("klt_pyramid_levels", "must be in [0, 6]");
  if (klt_max_iterations < 1) bad("klt_max_iterations", "must be >= 1");
  if (!(klt_epsilon > 0.0)) bad("klt_epsilon", "must be > 0");
  if (!(fb_max_error_px > 0.0)) bad("fb_max_error_px", "must be > 0");
  if (!(border_px >= 0.0)) bad("border_px", "must be >= 0");
  if (klt_reference_frames < 0) bad("klt_reference_frames", "must be >= 0 (0: off)");
  if (klt_reference_levels < -1 || klt_reference_levels > klt_pyramid_levels)
    bad("klt_reference_levels", "must be -1 (as klt_pyramid_levels) or in [0, klt_pyramid_levels]");
  if (klt_reference_views < 1 || klt_reference_views > 100) bad("klt_reference_views", "must be in [1, 100]");
}

FeatureTracker::FeatureTracker(PinholeRadtan camera, TrackerOptions options) : camera_(camera), options_(options) {
  camera_.validate();
  options_.validate();
}

void FeatureTracker::reset() {
  prev_image_.release();
  prev_pyramid_.clear();
  refs_.clear();
  tracks_.clear();
  frame_index_ = -1;
}

const std::vector<Track>& FeatureTracker::track(const cv::Mat& image, const std::optional<Eigen::Matrix3d>& R_cur_prev,
                                                const cv::Mat& mask) {
  if (image.empty() || image.type() != CV_8UC1)
    throw std::invalid_argument("FeatureTracker::track: image must be a non-empty CV_8UC1");
  if (image.cols != camera_.width_px || image.rows != camera_.height_px)
    throw std::invalid_argument("FeatureTracker::track: image is " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + ", camera is " + std::to_string(camera_.width_px) +
                                "x" + std::to_string(camera_.height_px));
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != image.size()))
    throw std::invalid_argument("FeatureTracker::track: mask must be CV_8UC1 of the image size");
  ++frame_index_;
  stats_ = {};
  const cv::Size win(options_.klt_window_px, options_.klt_window_px);
  // Built into the buffers of the pyramid before the previous one (same sizes: no allocation and
  // no fresh pages per frame; buildOpticalFlowPyramid reuses matching levels).
  std::vector<cv::Mat>& pyramid = spare_pyramid_;
  cv::buildOpticalFlowPyramid(image, pyramid, win, options_.klt_pyramid_levels);

  // Retire tracks that have lived max_track_frames frames.
  std::erase_if(tracks_, [&](const Track& t) {
    const bool old = frame_index_ - t.home_frame >= options_.max_track_frames;
    stats_.retired += old ? 1 : 0;
    return old;
  });

  if (!tracks_.empty() && !prev_pyramid_.empty()) {
    followTracks(pyramid, R_cur_prev, mask);
    if (options_.klt_reference_frames > 0) refineFromReference(pyramid);
  } else {
    tracks_.clear();
  }
  detect(image, mask, pyramid);
  if (options_.klt_reference_frames > 0 &&
      (refs_.empty() || frame_index_ - refs_.back().frame >= options_.klt_reference_frames))
    renewReference(image);
  prev_image_ = image;
  std::swap(prev_pyramid_, spare_pyramid_);
  return tracks_;
}

void FeatureTracker::followTracks(const std::vector<cv::Mat>& pyramid, const std::optional<Eigen::Matrix3d>& R_cur_prev,
                                  const cv::Mat& mask) {
  const cv::Size win(options_.klt_window_px, options_.klt_window_px);
  std::vector<cv::Point2f> p0, p1;
  p0.reserve(tracks_.size());
  p1.reserve(tracks_.size());
  for (const auto& t : tracks_) {
    p0.emplace_back(static_cast<float>(t.px_cur.x()), static_cast<float>(t.px_cur.y()));
    Eigen::Vector2d pred = t.px_cur;
    if (R_cur_prev && options_.use_gyro_prediction) {
      // A point at infinity moves by the rotation alone: m_cur ~ R_cur_prev m_prev.
      const auto q = camera_.project(*R_cur_prev * t.m_cur);
      if (q && camera_.inImage(*q)) pred = *q;
    }
    p1.emplace_back(static_cast<float>(pred.x()), static_cast<float>(pred.y()));
  }
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, options_.klt_max_iterations,
                              options_.klt_epsilon);
  // The per-point error is not used: cv::noArray() spares its extra window pass. Each point is
  // tracked independently, so the backward pass runs only on the forward survivors (inside the
  // border, off the mask): the same tracks as a backward pass over all of them, for less work.
  std::vector<uchar> st_f, st_b;
  cv::calcOpticalFlowPyrLK(prev_pyramid_, pyramid, p0, p1, st_f, cv::noArray(), win, options_.klt_pyramid_levels,
                           crit, cv::OPTFLOW_USE_INITIAL_FLOW);
  // Per track: 0 lost, 1 kept, 2 to be checked by the backward pass (the forward survivors).
  std::vector<char> keep(tracks_.size(), 0);
  std::vector<std::size_t> fwd;
  fwd.reserve(tracks_.size());
  std::vector<cv::Point2f> q1, pb;
  q1.reserve(tracks_.size());
  pb.reserve(tracks_.size());
  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    const Eigen::Vector2d q(p1[i].x, p1[i].y);
    const bool inside = camera_.inImage(q, options_.border_px);
    const bool masked = inside && !mask.empty() &&
                        mask.at<uchar>(static_cast<int>(std::lround(q.y())), static_cast<int>(std::lround(q.x()))) == 0;
    if (!st_f[i] || !inside || masked) {
      ++stats_.lost_klt;
      continue;
    }
    if (referenceChecks(tracks_[i])) {  // checked against the reference view instead
      keep[i] = 1;
      continue;
    }
    keep[i] = 2;
    fwd.push_back(i);
    q1.push_back(p1[i]);
    pb.push_back(p0[i]);
  }
  if (!q1.empty())
    cv::calcOpticalFlowPyrLK(pyramid, prev_pyramid_, q1, pb, st_b, cv::noArray(), win, options_.klt_pyramid_levels,
                             crit, cv::OPTFLOW_USE_INITIAL_FLOW);
  const double fb2 = options_.fb_max_error_px * options_.fb_max_error_px;
  for (std::size_t j = 0; j < fwd.size(); ++j) {
    const std::size_t i = fwd[j];
    const double dx = pb[j].x - p0[i].x, dy = pb[j].y - p0[i].y;
    keep[i] = st_b[j] && dx * dx + dy * dy <= fb2 ? 1 : 0;
    stats_.lost_fb += keep[i] ? 0 : 1;
  }
  std::vector<Track> kept;
  kept.reserve(tracks_.size());
  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    if (keep[i] != 1) continue;
    Track t = tracks_[i];
    t.px_cur = Eigen::Vector2d(p1[i].x, p1[i].y);
    t.m_cur = camera_.unproject(t.px_cur);
    t.age = static_cast<int>(frame_index_ - t.home_frame);
    kept.push_back(t);
  }
  tracks_ = std::move(kept);
  stats_.tracked = static_cast<int>(tracks_.size());
}

void FeatureTracker::refineFromReference(const std::vector<cv::Mat>& pyramid) {
  if (refs_.empty()) return;
  const cv::Size win(options_.klt_window_px, options_.klt_window_px);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, options_.klt_max_iterations,
                              options_.klt_epsilon);
  const int levels = referenceLevels();
  const double max2 = options_.fb_max_error_px * options_.fb_max_error_px;
  std::vector<char> disagreed(tracks_.size(), 0);
  // One KLT call per held view, over the tracks it holds (oldest view first).
  for (const auto& view : refs_) {
    std::vector<std::size_t> idx;
    std::vector<cv::Point2f> p_ref, p_new;
    for (std::size_t i = 0; i < tracks_.size(); ++i) {
      const Track& t = tracks_[i];
      if (t.ref_frame != view.frame) continue;
      idx.push_back(i);
      p_ref.emplace_back(static_cast<float>(t.px_ref.x()), static_cast<float>(t.px_ref.y()));
      p_new.emplace_back(static_cast<float>(t.px_cur.x()), static_cast<float>(t.px_cur.y()));  // seeded
    }
    if (idx.empty()) continue;
    std::vector<uchar> st;
    cv::calcOpticalFlowPyrLK(view.pyramid, pyramid, p_ref, p_new, st, cv::noArray(), win, levels, crit,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
    for (std::size_t j = 0; j < idx.size(); ++j) {
      const Eigen::Vector2d q(p_new[j].x, p_new[j].y);
      if (!st[j] || (q - tracks_[idx[j]].px_cur).squaredNorm() > max2 || !camera_.inImage(q, options_.border_px)) {
        ++stats_.ref_disagreed;
        disagreed[idx[j]] = 1;
        continue;
      }
      Track& t = tracks_[idx[j]];
      t.px_cur = q;
      t.m_cur = camera_.unproject(q);
      ++stats_.refined;
    }
  }
  if (!options_.reference_replaces_fb) return;  // a disagreement keeps the frame-to-frame answer
  std::vector<Track> kept;
  kept.reserve(tracks_.size());
  for (std::size_t i = 0; i < tracks_.size(); ++i)
    if (!disagreed[i]) kept.push_back(tracks_[i]);
  stats_.lost_fb += static_cast<int>(tracks_.size() - kept.size());
  tracks_ = std::move(kept);
  stats_.tracked = static_cast<int>(tracks_.size());
}

const FeatureTracker::ReferenceView* FeatureTracker::heldView(std::int64_t frame) const {
  if (frame < 0) return nullptr;
  for (const auto& view : refs_)
    if (view.frame == frame) return &view;
  return nullptr;
}

int FeatureTracker::referenceLevels() const {
  return options_.klt_reference_levels < 0 ? options_.klt_pyramid_levels : options_.klt_reference_levels;
}

bool FeatureTracker::referenceChecks(const Track& t) const {
  return options_.reference_replaces_fb && options_.klt_reference_frames > 0 && heldView(t.ref_frame) != nullptr;
}

void FeatureTracker::renewReference(const cv::Mat& image) {
  // Built again from the image: KLT needs the padded borders that buildOpticalFlowPyramid gives
  // its levels, and the frame pyramids' buffers are reused. Only the levels the reference pass
  // climbs are built. The oldest view's buffers are reused once klt_reference_views are held.
  ReferenceView view;
  if (static_cast<int>(refs_.size()) >= options_.klt_reference_views) {
    view = std::move(refs_.front());
    refs_.pop_front();
  }
  const int levels = referenceLevels();
  cv::buildOpticalFlowPyramid(image, view.pyramid, cv::Size(options_.klt_window_px, options_.klt_window_px), levels);
  view.frame = frame_index_;
  refs_.push_back(std::move(view));
  // New tracks, and those whose view was dropped, take this one; the others keep theirs.
  for (auto& t : tracks_) {
    if (heldView(t.ref_frame)) continue;
    t.ref_frame = frame_index_;
    t.px_ref = t.px_cur;
  }
}

void goodFeaturesInMask(const cv::Mat& image, std::vector<cv::Point2f>& corners, int max_corners, double quality_level,
                        double min_distance_px, const cv::Mat& mask, int block_size) {
  corners.clear();
  if (mask.empty()) {
    cv::goodFeaturesToTrack(image, corners, max_corners, quality_level, min_distance_px, mask, block_size, false);
    return;
  }
  const cv::Rect kept = cv::boundingRect(mask);
  if (kept.area() == 0) return;  // nothing kept: Shi-Tomasi would find nothing either
  // Sobel's 3x3 aperture reads real pixels beyond the submatrix; the box filter over block_size
  // and the 3x3 dilation of the non-maximum test pad at its edge: a margin of both keeps every
  // eigenvalue and maximum inside the mask as the whole image's. The outermost row and column of
  // the submatrix are never candidates, as those of the image are not.
  const int margin = block_size / 2 + 3;
  const cv::Rect roi = (kept + cv::Size(2 * margin, 2 * margin) - cv::Point(margin, margin)) & cv::Rect(0, 0, image.cols, image.rows);
  cv::goodFeaturesToTrack(image(roi), corners, max_corners, quality_level, min_distance_px, mask(roi), block_size, false);
  for (auto& c : corners) c += cv::Point2f(static_cast<float>(roi.x), static_cast<float>(roi.y));
}

void FeatureTracker::detect(const cv::Mat& image, const cv::Mat& user_mask, const std::vector<cv::Mat>& pyramid) {
  // New features every frame: at least one cohort's share, so that tracks do not all retire in
  // the same frame (which would leave a frame with almost no correspondences every 5 frames).
  const int cohort = options_.max_features / (options_.max_track_frames - 1);
  const int need = std::max(options_.max_features - static_cast<int>(tracks_.size()), cohort);
  cv::Mat mask = user_mask.empty() ? cv::Mat(image.size(), CV_8UC1, cv::Scalar(255)) : user_mask.clone();
  const int b = static_cast<int>(std::ceil(options_.border_px));
  if (b > 0) {
    mask.rowRange(0, std::min(b, mask.rows)).setTo(0);
    mask.rowRange(std::max(mask.rows - b, 0), mask.rows).setTo(0);
    mask.colRange(0, std::min(b, mask.cols)).setTo(0);
    mask.colRange(std::max(mask.cols - b, 0), mask.cols).setTo(0);
  }
  const int r = static_cast<int>(std::lround(options_.min_distance_px));
  std::vector<int> per_cell(static_cast<std::size_t>(options_.grid_cols * options_.grid_rows), 0);
  auto cellOf = [&](double x, double y) {
    const int cx = std::clamp(static_cast<int>(x * options_.grid_cols / image.cols), 0, options_.grid_cols - 1);
    const int cy = std::clamp(static_cast<int>(y * options_.grid_rows / image.rows), 0, options_.grid_rows - 1);
    return static_cast<std::size_t>(cy * options_.grid_cols + cx);
  };
  for (const auto& t : tracks_) {
    cv::circle(mask, cv::Point(static_cast<int>(std::lround(t.px_cur.x())), static_cast<int>(std::lround(t.px_cur.y()))),
               r, cv::Scalar(0), -1);
    ++per_cell[cellOf(t.px_cur.x(), t.px_cur.y())];
  }
  // One Shi-Tomasi call over the whole image (cheaper than one per cell), then a per-cell cap so
  // that features spread over the frame instead of piling onto the most textured quay.
  std::vector<cv::Point2f> corners;
  // buildOpticalFlowPyramid stores image, derivatives per level: level 1's image is element 2.
  const bool half = options_.detect_half_resolution && pyramid.size() >= 3;
  if (half) {
    const cv::Mat& level1 = pyramid[2];
    cv::Mat mask_half;
    cv::resize(mask, mask_half, level1.size(), 0.0, 0.0, cv::INTER_NEAREST);
    goodFeaturesInMask(level1, corners, std::max(4 * need, 64), options_.quality_level, 0.5 * options_.min_distance_px,
                       mask_half, std::max(3, options_.block_size / 2 + 1));
    for (auto& c : corners) c *= 2.0f;  // pyrDown: half-resolution pixel i sits on full-resolution 2i
  } else {
    goodFeaturesInMask(image, corners, std::max(4 * need, 64), options_.quality_level, options_.min_distance_px, mask,
                       options_.block_size);
  }
  const int cells = options_.grid_cols * options_.grid_rows;
  const int cap = std::max(1, (options_.max_features + cells - 1) / cells);
  int added = 0;
  for (const auto& c : corners) {
    if (added >= need) break;
    if (!camera_.inImage(Eigen::Vector2d(c.x, c.y), options_.border_px)) continue;
    if (half && mask.at<uchar>(static_cast<int>(std::lround(c.y)), static_cast<int>(std::lround(c.x))) == 0) continue;
    const std::size_t cell = cellOf(c.x, c.y);
    if (per_cell[cell] >= cap) continue;
    ++per_cell[cell];
    Track t;
    t.id = next_id_++;
    t.home_frame = frame_index_;
    t.age = 0;
    t.px_home = t.px_cur = Eigen::Vector2d(c.x, c.y);
    t.m_home = t.m_cur = camera_.unproject(t.px_home);
    tracks_.push_back(t);
    ++added;
  }
  stats_.detected = added;
}

}  // namespace tamar
