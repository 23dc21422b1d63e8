// The run report's figures: the overview plots (plot_report.py over the run folder), each
// estimator's paper triplet (plot_run.py), and sample camera frames with their tracked features
// drawn (OpenCV). Called by the scenario runner once metrics.json is written.
#pragma once

#include <Eigen/Geometry>
#include <deque>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "report.hpp"
#include "tamar/estimator/feature_tracker.hpp"
#include "tamar/estimator/messages.hpp"
#include "tamar/eval/metrics.hpp"
#include "tamar/eval/paper_metric.hpp"
#include "tamar/eval/plots.hpp"

namespace tamar::tools {

/// A few consecutive frames ending at the one to show, with the true camera attitude of each.
struct SampleFrames {
  std::string name;                    ///< file stem: "outage_start"
  std::string what;                    ///< caption start: "GPS lost"
  std::vector<CameraFrame> frames;     ///< oldest first; the last is drawn
  std::vector<Eigen::Matrix3d> R_world_cam;
};

/// Keeps the last `n` frames (references to their pixels, no copies) and their attitudes.
class FrameHistory {
 public:
  explicit FrameHistory(std::size_t n) : n_(n) {}
  void push(const CameraFrame& f, const Eigen::Matrix3d& R_world_cam);
  SampleFrames snapshot(const std::string& name, const std::string& what) const;
  bool empty() const { return frames_.empty(); }

 private:
  std::size_t n_;
  std::deque<CameraFrame> frames_;
  std::deque<Eigen::Matrix3d> R_;
};

/// How the sample frames' features are found: the paper estimator's tracker and water mask.
struct FeatureDrawOptions {
  PinholeRadtan camera;
  TrackerOptions tracker;
  double water_mask_below_horizon_deg = 0.0;  ///< <= 0: no mask
};

/// Tracks through `sample.frames` with a fresh tracker (the true rotation as the gyro
/// prediction, the water mask from the true attitude) and writes the last frame with its tracks
/// (home view to current position) to `png`. Returns the caption.
std::string drawTrackedFeatures(const SampleFrames& sample, const FeatureDrawOptions& options,
                                const std::filesystem::path& png);

/// What the run's figures are drawn from (pointers stay owned by the caller).
struct RunFigureInput {
  std::filesystem::path out_dir;
  std::string title;                                          ///< scenario name
  std::vector<std::string> estimators;                        ///< run order
  std::map<std::string, const eval::TruthResult*> truth;
  std::map<std::string, const eval::PaperMetricResult*> paper;
  const eval::PaperMetricResult* paper_floor = nullptr;
  std::optional<eval::MapBackground> background;
  std::vector<SampleFrames> samples;
  FeatureDrawOptions features;
};

/// Draws every figure (each failure is logged and named in the report's plots_note) and returns
/// the report's content beside `metrics`.
RunReport drawRunFigures(const RunFigureInput& input, const nlohmann::json& metrics);

}  // namespace tamar::tools
