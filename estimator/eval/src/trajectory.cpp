#include "tamar/eval/trajectory.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>

namespace tamar::eval {

StampedPose stampedPose(TimeNs t_ns, const Eigen::Isometry3d& T_world_frame) {
  StampedPose p;
  p.t_ns = t_ns;
  p.p_body_in_world_m = T_world_frame.translation();
  p.q_world_body = Eigen::Quaterniond(T_world_frame.linear()).normalized();
  return p;
}

Trajectory cameraTrajectory(const std::string& source, const std::vector<PoseEstimate>& poses) {
  Trajectory t;
  t.source = source;
  for (const auto& pose : poses) t.poses.push_back(stampedPose(pose.t_ns, pose.T_world_cam));
  return t;
}

Eigen::Matrix3Xd positions(const Trajectory& traj) {
  Eigen::Matrix3Xd p(3, static_cast<Eigen::Index>(traj.poses.size()));
  for (std::size_t k = 0; k < traj.poses.size(); ++k) p.col(static_cast<Eigen::Index>(k)) = traj.poses[k].p_body_in_world_m;
  return p;
}

std::vector<double> distanceTravelled(const Trajectory& traj) {
  std::vector<double> d(traj.poses.size(), 0.0);
  for (std::size_t k = 1; k < traj.poses.size(); ++k)
    d[k] = d[k - 1] + (traj.poses[k].p_body_in_world_m - traj.poses[k - 1].p_body_in_world_m).norm();
  return d;
}

double pathLength(const Trajectory& traj) {
  const auto d = distanceTravelled(traj);
  return d.empty() ? 0.0 : d.back();
}

TimeWindow parseTimeWindow(const std::string& text) {
  const auto colon = text.find(':');
  auto fail = [&](const std::string& why) {
    return std::invalid_argument("window '" + text + "': " + why + " (expected T0:T1 in seconds)");
  };
  if (colon == std::string::npos) throw fail("no ':'");
  auto parse = [&](std::string_view s) {
    double v = 0.0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v))
      throw fail("'" + std::string(s) + "' is not a number");
    return v;
  };
  const std::string_view all(text);
  const double t0 = parse(all.substr(0, colon));
  const double t1 = parse(all.substr(colon + 1));
  if (!(t1 > t0)) throw fail("T1 must be greater than T0");
  return {secondsToNs(t0), secondsToNs(t1)};
}

Trajectory cropToWindow(const Trajectory& traj, const TimeWindow& window) {
  if (!traj.has_timestamps)
    throw std::invalid_argument("cannot crop '" + traj.source + "' to a time window: it has no timestamps");
  Trajectory out = traj;
  out.poses.clear();
  for (const auto& p : traj.poses)
    if (p.t_ns >= window.begin_ns && p.t_ns <= window.end_ns) out.poses.push_back(p);
  return out;
}

std::optional<TimeWindow> commonTimeInterval(const Trajectory& a, const Trajectory& b) {
  if (a.poses.empty() || b.poses.empty() || !a.has_timestamps || !b.has_timestamps) return std::nullopt;
  const TimeNs begin = std::max(a.poses.front().t_ns, b.poses.front().t_ns);
  const TimeNs end = std::min(a.poses.back().t_ns, b.poses.back().t_ns);
  if (end < begin) return std::nullopt;
  return TimeWindow{begin, end};
}

}  // namespace tamar::eval
