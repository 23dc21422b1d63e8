#include "report_figures.hpp"

#include "estimator_registry.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <future>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tamar/estimator/water_mask.hpp"

namespace tamar::tools {

namespace fs = std::filesystem;

void FrameHistory::push(const CameraFrame& f, const Eigen::Matrix3d& R_world_cam) {
  frames_.push_back(f);
  R_.push_back(R_world_cam);
  while (frames_.size() > n_) {
    frames_.pop_front();
    R_.pop_front();
  }
}

SampleFrames FrameHistory::snapshot(const std::string& name, const std::string& what) const {
  SampleFrames s;
  s.name = name;
  s.what = what;
  s.frames.assign(frames_.begin(), frames_.end());
  s.R_world_cam.assign(R_.begin(), R_.end());
  return s;
}

std::string drawTrackedFeatures(const SampleFrames& sample, const FeatureDrawOptions& o, const fs::path& png) {
  if (sample.frames.empty()) throw std::invalid_argument("drawTrackedFeatures: no frames");
  FeatureTracker tracker(o.camera, o.tracker);
  cv::Mat mask;
  for (std::size_t k = 0; k < sample.frames.size(); ++k) {
    std::optional<Eigen::Matrix3d> R_cur_prev;
    if (k > 0) R_cur_prev = sample.R_world_cam[k].transpose() * sample.R_world_cam[k - 1];
    mask = o.water_mask_below_horizon_deg > 0.0
               ? belowHorizonMask(o.camera, sample.R_world_cam[k], o.water_mask_below_horizon_deg)
               : cv::Mat();
    tracker.track(sample.frames[k].image, R_cur_prev, mask);
  }
  const cv::Mat& grey = sample.frames.back().image;
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  if (!mask.empty()) {  // the masked water, tinted blue
    cv::Mat tint(bgr.size(), bgr.type(), cv::Scalar(160, 60, 0));
    cv::Mat blended;
    cv::addWeighted(bgr, 0.6, tint, 0.4, 0.0, blended);
    blended.copyTo(bgr, mask == 0);
  }
  int fresh = 0, carried = 0;
  for (const auto& t : tracker.tracks()) {
    const cv::Point cur(cvRound(t.px_cur.x()), cvRound(t.px_cur.y()));
    if (t.age == 0) {
      ++fresh;
      cv::circle(bgr, cur, 3, cv::Scalar(0, 220, 255), 1, cv::LINE_AA);
    } else {
      ++carried;
      cv::line(bgr, cv::Point(cvRound(t.px_home.x()), cvRound(t.px_home.y())), cur, cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
      cv::circle(bgr, cur, 3, cv::Scalar(0, 0, 255), -1, cv::LINE_AA);
    }
  }
  char text[200];
  std::snprintf(text, sizeof text, "%s, t = %.2f s: %d tracks (%d carried, %d new)", sample.what.c_str(),
                nsToSeconds(sample.frames.back().t_ns), fresh + carried, carried, fresh);
  cv::rectangle(bgr, cv::Point(0, 0), cv::Point(bgr.cols, 30), cv::Scalar(0, 0, 0), -1);
  cv::putText(bgr, text, cv::Point(8, 21), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  if (!cv::imwrite(png.string(), bgr)) throw std::runtime_error("cannot write " + png.string());
  return std::string(text) +
         ". Red dots: tracks carried from earlier frames, green lines back to their home view; yellow rings: "
         "new detections; blue tint: the water mask. Drawn by re-running the paper estimator's tracker (same "
         "options) over the " +
         std::to_string(sample.frames.size()) + " frames up to this one, with the true attitude as gyro prediction.";
}

namespace {

/// The per-estimator plots' inputs of a run, written into plots/<estimator>/ (and the paper
/// metric's floor into plots/paper_floor/, for the overview).
struct TripletInputs {
  std::vector<eval::RunPlotInput> inputs;
  std::vector<fs::path> dirs;
  std::vector<std::string> names;
};

TripletInputs writeTripletInputs(const RunFigureInput& in, std::string& note) {
  TripletInputs t;
  for (const auto& name : in.estimators) {
    eval::RunPlotInput p;
    p.title = in.title + " - " + name;
    p.background = in.background;
    if (const auto it = in.paper.find(name); it != in.paper.end()) p.paper = it->second;
    if (const auto it = in.truth.find(name); it != in.truth.end()) p.truth = it->second;
    if (!p.paper && !p.truth) {
      note += name + ": nothing to plot (no evaluation). ";
      continue;
    }
    t.dirs.push_back(in.out_dir / "plots" / name);
    eval::writeRunPlotInput(p, t.dirs.back());
    t.inputs.push_back(p);
    t.names.push_back(name);
  }
  if (in.paper_floor) {  // the floor's samples, drawn in the paper-metric overlay
    eval::RunPlotInput p;
    p.paper = in.paper_floor;
    eval::writeRunPlotInput(p, in.out_dir / "plots" / "paper_floor");
  }
  return t;
}

void drawTriplets(const RunFigureInput& in, const TripletInputs& t, RunReport& report, std::string& note) {
  if (t.inputs.empty()) return;
  try {
    const auto plots = eval::plotRuns(t.inputs, t.dirs, {}, true);  // one interpreter for every estimator
    for (std::size_t i = 0; i < plots.size(); ++i) {
      const std::string& name = t.names[i];
      if (!plots[i].error.empty()) {
        spdlog::warn("plots for {} failed: {}", name, plots[i].error);
        note += "plots for " + name + " failed: " + plots[i].error + ". ";
        continue;
      }
      for (const auto& png : plots[i].pngs) {
        if (png.stem() == "truth_error") continue;  // the overlay shows it beside the others
        report.triplets[name].push_back({name + ": " + png.stem().string(), fs::relative(png, in.out_dir).string()});
      }
    }
  } catch (const std::exception& e) {
    spdlog::warn("plots failed: {}", e.what());
    note += std::string("plots failed: ") + e.what() + ". ";
  }
}

/// plot_report.py's three figures (its own interpreter: it runs beside drawTriplets' one).
void drawOverview(const RunFigureInput& in, RunReport& report, std::string& note) {
  try {
    const auto order = orderedEstimators(in.estimators);
    const char* captions[] = {
        "Truth (black), the GPS fixes given to the estimators (white dots), the fixes withheld from them in the "
        "outage or a dropout (grey crosses, \"withheld\"), the planned route (yellow dashes) and every estimator "
        "unaligned; left the whole run, right the outage. Yellow triangle: GPS lost; green triangle: end of the "
        "outage.",
        "Unaligned error against truth over the outage, every estimator (log scale).",
        "The paper's metric over the outage, every estimator, and its floor (the true track scored against GPS)."};
    int k = 0;
    for (const auto& png : eval::plotRunOverview(in.out_dir, order, baselineEstimator()))
      report.overview.push_back({captions[k++], fs::relative(png, in.out_dir).string()});
  } catch (const std::exception& e) {
    spdlog::warn("overview plots failed: {}", e.what());
    note += std::string("overview plots failed: ") + e.what() + ". ";
  }
}

}  // namespace

RunReport drawRunFigures(const RunFigureInput& in, const nlohmann::json& metrics) {
  RunReport report;
  report.metrics = metrics;
  std::string note;
  const auto cap = eval::probePlotting();
  if (!cap.available) {
    note = "plots skipped: " + cap.detail + ". ";
  } else {
    // Two interpreters at once (the overview reads the triplets' inputs, written first): on
    // two cores the report's figures take the time of the slower.
    TripletInputs inputs;
    try {
      inputs = writeTripletInputs(in, note);
    } catch (const std::exception& e) {
      spdlog::warn("plot inputs failed: {}", e.what());
      note += std::string("plot inputs failed: ") + e.what() + ". ";
    }
    RunReport overview;
    std::string overview_note;
    auto pending = std::async(std::launch::async, [&] { drawOverview(in, overview, overview_note); });
    drawTriplets(in, inputs, report, note);
    pending.get();
    report.overview = std::move(overview.overview);
    note += overview_note;
  }
  fs::create_directories(in.out_dir / "frames");
  for (const auto& s : in.samples) {
    try {
      const auto png = in.out_dir / "frames" / (s.name + ".png");
      const std::string caption = drawTrackedFeatures(s, in.features, png);
      report.frames.push_back({caption, fs::relative(png, in.out_dir).string()});
    } catch (const std::exception& e) {
      spdlog::warn("sample frame {} failed: {}", s.name, e.what());
      note += "sample frame " + s.name + " failed: " + e.what() + ". ";
    }
  }
  report.plots_note = note;
  return report;
}

}  // namespace tamar::tools
