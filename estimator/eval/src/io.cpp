#include "tamar/eval/io.hpp"

#include <GeographicLib/LocalCartesian.hpp>

#include <Eigen/SVD>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace tamar::eval {
namespace {

constexpr double kMaxCoordinateM = 1e9;

std::string describe(const std::filesystem::path& file, std::size_t line, const std::string& reason) {
  return file.string() + ":" + std::to_string(line) + ": " + reason;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

/// Splits on `sep` (',') or on runs of white space (sep == 0).
std::vector<std::string_view> split(std::string_view line, char sep) {
  std::vector<std::string_view> out;
  if (sep != 0) {
    std::size_t start = 0;
    while (true) {
      const auto pos = line.find(sep, start);
      out.push_back(trim(line.substr(start, pos == std::string_view::npos ? std::string_view::npos : pos - start)));
      if (pos == std::string_view::npos) break;
      start = pos + 1;
    }
    return out;
  }
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    const std::size_t b = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
  return out;
}

/// A line-by-line reader that knows where it is, for error messages.
class LineReader {
 public:
  explicit LineReader(const std::filesystem::path& file) : file_(file), in_(file) {
    if (!in_) throw TrajectoryFileError(file, 0, "cannot open for reading");
  }
  /// Next line that is neither blank nor a comment ('#'); false at the end.
  bool next(std::string& line) {
    while (std::getline(in_, line)) {
      ++line_no_;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const auto t = trim(line);
      if (t.empty() || t.front() == '#') continue;
      return true;
    }
    if (in_.bad()) throw TrajectoryFileError(file_, line_no_, "read error");
    return false;
  }
  std::size_t line() const { return line_no_; }
  [[noreturn]] void fail(const std::string& reason) const { throw TrajectoryFileError(file_, line_no_, reason); }

  double number(std::string_view field, const char* what) const {
    double v = 0.0;
    const auto r = std::from_chars(field.data(), field.data() + field.size(), v);
    if (field.empty() || r.ec != std::errc() || r.ptr != field.data() + field.size())
      fail(std::string(what) + ": '" + std::string(field) + "' is not a number");
    if (!std::isfinite(v)) fail(std::string(what) + " is not finite");
    return v;
  }
  /// A position coordinate: finite and within kMaxCoordinateM (beyond it is no place on or near
  /// the Earth, and squares of it would overflow the metrics).
  double coordinate(std::string_view field, const char* what) const {
    const double v = number(field, what);
    if (std::abs(v) > kMaxCoordinateM)
      fail(std::string(what) + " " + std::string(field) + " m is out of range (|value| <= 1e9 m)");
    return v;
  }
  std::int64_t integer(std::string_view field, const char* what) const {
    std::int64_t v = 0;
    const auto r = std::from_chars(field.data(), field.data() + field.size(), v);
    if (field.empty() || r.ec != std::errc() || r.ptr != field.data() + field.size())
      fail(std::string(what) + ": '" + std::string(field) + "' is not an integer");
    return v;
  }
  /// Seconds as written ("12.5", "1.4037e+09") to ns; plain decimals are converted exactly.
  TimeNs seconds(std::string_view field, const char* what) const {
    const bool plain = !field.empty() && std::all_of(field.begin(), field.end(), [](char c) {
      return std::isdigit(static_cast<unsigned char>(c)) || c == '.';
    }) && std::count(field.begin(), field.end(), '.') <= 1;
    if (plain) {
      const auto dot = field.find('.');
      const auto ipart = field.substr(0, dot);
      std::int64_t sec = 0;
      if (!ipart.empty()) {
        const auto r = std::from_chars(ipart.data(), ipart.data() + ipart.size(), sec);
        if (r.ec != std::errc()) fail(std::string(what) + ": '" + std::string(field) + "' out of range");
      }
      std::int64_t frac_ns = 0;
      if (dot != std::string_view::npos) {
        auto frac = field.substr(dot + 1);
        std::int64_t scale = 100'000'000;
        for (std::size_t k = 0; k < frac.size() && k < 9; ++k, scale /= 10) frac_ns += (frac[k] - '0') * scale;
        if (frac.size() > 9 && frac[9] >= '5') ++frac_ns;  // round half up at the tenth digit
      }
      if (sec > 9'000'000'000) fail(std::string(what) + " out of range");
      return sec * kNsPerSecond + frac_ns;
    }
    const double s = number(field, what);
    if (std::abs(s) > 9.0e9) fail(std::string(what) + " out of range");
    return secondsToNs(s);
  }

 private:
  std::filesystem::path file_;
  std::ifstream in_;
  std::size_t line_no_ = 0;
};

Eigen::Quaterniond checkedQuaternion(const LineReader& r, double w, double x, double y, double z) {
  Eigen::Quaterniond q(w, x, y, z);
  const double n = q.norm();
  if (std::abs(n - 1.0) > 1e-2)
    r.fail("quaternion norm " + std::to_string(n) + " is not 1 (tolerance 0.01)");
  q.normalize();
  return q;
}

/// Time must not go backwards; a repeated timestamp is kept and counted.
void checkIncreasing(const LineReader& r, Trajectory& traj, TimeNs t_ns) {
  if (traj.poses.empty()) return;
  if (t_ns < traj.poses.back().t_ns)
    r.fail("timestamp " + std::to_string(t_ns) + " ns goes back in time (previous " +
           std::to_string(traj.poses.back().t_ns) + " ns)");
  if (t_ns == traj.poses.back().t_ns) ++traj.repeated_timestamps;
}

void requireNonEmpty(const std::filesystem::path& file, const Trajectory& traj) {
  if (traj.poses.empty()) throw TrajectoryFileError(file, 0, "no poses in file");
}

std::ofstream openForWriting(const std::filesystem::path& file) {
  std::ofstream out(file);
  if (!out) throw TrajectoryFileError(file, 0, "cannot open for writing");
  return out;
}

void finishWriting(std::ofstream& out, const std::filesystem::path& file) {
  out.flush();
  if (!out) throw TrajectoryFileError(file, 0, "write failed");
}

/// Exact decimal seconds "s.nnnnnnnnn" from ns (no rounding, so TUM files round-trip bit for bit).
std::string secondsText(TimeNs t_ns) {
  const bool neg = t_ns < 0;
  const std::uint64_t a = neg ? static_cast<std::uint64_t>(-(t_ns + 1)) + 1 : static_cast<std::uint64_t>(t_ns);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%s%llu.%09llu", neg ? "-" : "", static_cast<unsigned long long>(a / 1'000'000'000ULL),
                static_cast<unsigned long long>(a % 1'000'000'000ULL));
  return buf;
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

TrajectoryFileError::TrajectoryFileError(const std::filesystem::path& file, std::size_t line, const std::string& reason)
    : std::runtime_error(describe(file, line, reason)), file_(file), line_(line) {}

std::string_view toString(TrajectoryFormat f) {
  switch (f) {
    case TrajectoryFormat::kTum: return "tum";
    case TrajectoryFormat::kKitti: return "kitti";
    case TrajectoryFormat::kEuroc: return "euroc";
    case TrajectoryFormat::kGps: return "gps";
  }
  return "unknown";
}

TrajectoryFormat trajectoryFormatFromString(std::string_view text) {
  for (auto f : {TrajectoryFormat::kTum, TrajectoryFormat::kKitti, TrajectoryFormat::kEuroc, TrajectoryFormat::kGps})
    if (toString(f) == text) return f;
  throw std::invalid_argument("unknown trajectory format '" + std::string(text) + "' (tum, kitti, euroc, gps)");
}

TrajectoryFormat detectTrajectoryFormat(const std::filesystem::path& file) {
  LineReader r(file);
  std::string line;
  if (!r.next(line)) throw TrajectoryFileError(file, r.line(), "empty file: cannot detect its format");
  if (line.find(',') != std::string::npos) {
    const auto n = split(line, ',').size();
    if (n == 4) return TrajectoryFormat::kGps;
    if (n >= 8) return TrajectoryFormat::kEuroc;
    r.fail("cannot detect the format: " + std::to_string(n) + " comma-separated fields (EuRoC has >= 8, GPS 4)");
  }
  const auto n = split(line, 0).size();
  if (n == 8) return TrajectoryFormat::kTum;
  if (n == 12) return TrajectoryFormat::kKitti;
  r.fail("cannot detect the format: " + std::to_string(n) + " fields (TUM has 8, KITTI 12)");
}

Trajectory readTum(const std::filesystem::path& file) {
  LineReader r(file);
  Trajectory traj;
  traj.source = file.string();
  std::string line;
  while (r.next(line)) {
    const auto f = split(line, 0);
    if (f.size() != 8) r.fail("expected 8 fields 't x y z qx qy qz qw', found " + std::to_string(f.size()));
    StampedPose p;
    p.t_ns = r.seconds(f[0], "timestamp");
    p.p_body_in_world_m = {r.coordinate(f[1], "x"), r.coordinate(f[2], "y"), r.coordinate(f[3], "z")};
    p.q_world_body = checkedQuaternion(r, r.number(f[7], "qw"), r.number(f[4], "qx"), r.number(f[5], "qy"),
                                       r.number(f[6], "qz"));
    checkIncreasing(r, traj, p.t_ns);
    traj.poses.push_back(p);
  }
  requireNonEmpty(file, traj);
  return traj;
}

void writeTum(const Trajectory& traj, const std::filesystem::path& file) {
  auto out = openForWriting(file);
  out << "# t_s x_m y_m z_m qx qy qz qw\n";
  for (std::size_t k = 0; k < traj.poses.size(); ++k) {
    const auto& p = traj.poses[k];
    const TimeNs t = traj.has_timestamps ? p.t_ns : static_cast<TimeNs>(k) * kNsPerSecond;
    const auto& q = p.q_world_body;
    out << secondsText(t) << ' ' << num(p.p_body_in_world_m.x()) << ' ' << num(p.p_body_in_world_m.y()) << ' '
        << num(p.p_body_in_world_m.z()) << ' ' << num(q.x()) << ' ' << num(q.y()) << ' ' << num(q.z()) << ' '
        << num(q.w()) << '\n';
  }
  finishWriting(out, file);
}

Trajectory readKitti(const std::filesystem::path& poses_file, const std::optional<std::filesystem::path>& times_file) {
  LineReader r(poses_file);
  Trajectory traj;
  traj.source = poses_file.string();
  traj.has_timestamps = times_file.has_value();
  std::string line;
  while (r.next(line)) {
    const auto f = split(line, 0);
    if (f.size() != 12) r.fail("expected 12 fields (3x4 row-major [R | p]), found " + std::to_string(f.size()));
    Eigen::Matrix3d R;
    Eigen::Vector3d p;
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) R(row, col) = r.number(f[static_cast<std::size_t>(row * 4 + col)], "rotation entry");
      p(row) = r.coordinate(f[static_cast<std::size_t>(row * 4 + 3)], "translation entry");
    }
    const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (ortho > 1e-2 || R.determinant() < 0.0)
      r.fail("rotation is not orthonormal with det +1 (max |R^T R - I| = " + std::to_string(ortho) + ")");
    // Nearest rotation (SVD projection): file values are rounded to ~7 digits.
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix3d R_clean = svd.matrixU() * svd.matrixV().transpose();
    StampedPose pose;
    pose.t_ns = static_cast<TimeNs>(traj.poses.size()) * kNsPerSecond;  // placeholder without times
    pose.p_body_in_world_m = p;
    pose.q_world_body = Eigen::Quaterniond(R_clean).normalized();
    traj.poses.push_back(pose);
  }
  requireNonEmpty(poses_file, traj);
  if (times_file) {
    LineReader t(*times_file);
    std::size_t k = 0;
    TimeNs prev = 0;
    while (t.next(line)) {
      const auto f = split(line, 0);
      if (f.size() != 1) t.fail("expected one time (s) per line, found " + std::to_string(f.size()) + " fields");
      if (k >= traj.poses.size())
        t.fail("more times than poses in " + poses_file.string() + " (" + std::to_string(traj.poses.size()) + ")");
      const TimeNs ti = t.seconds(f[0], "time");
      if (k > 0 && ti <= prev) t.fail("time does not increase");
      traj.poses[k++].t_ns = prev = ti;
    }
    if (k != traj.poses.size())
      throw TrajectoryFileError(*times_file, t.line(), "has " + std::to_string(k) + " times but " + poses_file.string() +
                                                           " has " + std::to_string(traj.poses.size()) + " poses");
  }
  return traj;
}

void writeKitti(const Trajectory& traj, const std::filesystem::path& poses_file,
                const std::optional<std::filesystem::path>& times_file) {
  auto out = openForWriting(poses_file);
  for (const auto& p : traj.poses) {
    const Eigen::Matrix3d R = p.q_world_body.toRotationMatrix();
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) out << num(R(row, col)) << ' ';
      out << num(p.p_body_in_world_m(row)) << (row == 2 ? '\n' : ' ');
    }
  }
  finishWriting(out, poses_file);
  if (times_file) {
    auto tout = openForWriting(*times_file);
    for (const auto& p : traj.poses) tout << secondsText(p.t_ns) << '\n';
    finishWriting(tout, *times_file);
  }
}

Trajectory readEurocGroundTruth(const std::filesystem::path& file) {
  LineReader r(file);
  Trajectory traj;
  traj.source = file.string();
  std::string line;
  while (r.next(line)) {
    const auto f = split(line, ',');
    if (f.size() < 8)
      r.fail("expected at least 8 comma-separated fields 't_ns, px, py, pz, qw, qx, qy, qz', found " +
             std::to_string(f.size()));
    StampedPose p;
    p.t_ns = r.integer(f[0], "timestamp (ns)");
    p.p_body_in_world_m = {r.coordinate(f[1], "p_x"), r.coordinate(f[2], "p_y"), r.coordinate(f[3], "p_z")};
    p.q_world_body = checkedQuaternion(r, r.number(f[4], "q_w"), r.number(f[5], "q_x"), r.number(f[6], "q_y"),
                                       r.number(f[7], "q_z"));
    for (std::size_t k = 8; k < f.size(); ++k) (void)r.number(f[k], ("column " + std::to_string(k + 1)).c_str());
    checkIncreasing(r, traj, p.t_ns);
    traj.poses.push_back(p);
  }
  requireNonEmpty(file, traj);
  return traj;
}

void writeEurocGroundTruth(const Trajectory& traj, const std::filesystem::path& file) {
  auto out = openForWriting(file);
  out << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n";
  for (const auto& p : traj.poses) {
    const auto& q = p.q_world_body;
    out << p.t_ns << ',' << num(p.p_body_in_world_m.x()) << ',' << num(p.p_body_in_world_m.y()) << ','
        << num(p.p_body_in_world_m.z()) << ',' << num(q.w()) << ',' << num(q.x()) << ',' << num(q.y()) << ','
        << num(q.z()) << '\n';
  }
  finishWriting(out, file);
}

std::vector<GpsFix> readGpsFixes(const std::filesystem::path& file) {
  LineReader r(file);
  std::vector<GpsFix> fixes;
  std::string line;
  while (r.next(line)) {
    const auto f = split(line, ',');
    if (f.size() != 4)
      r.fail("expected 4 comma-separated fields 't_ns,latitude_deg,longitude_deg,altitude_m', found " +
             std::to_string(f.size()));
    GpsFix g;
    g.t_ns = r.integer(f[0], "t_ns");
    g.latitude_deg = r.number(f[1], "latitude_deg");
    g.longitude_deg = r.number(f[2], "longitude_deg");
    g.altitude_m = r.number(f[3], "altitude_m");
    if (std::abs(g.latitude_deg) > 90.0) r.fail("latitude_deg " + std::to_string(g.latitude_deg) + " outside [-90, 90]");
    if (std::abs(g.longitude_deg) > 180.0)
      r.fail("longitude_deg " + std::to_string(g.longitude_deg) + " outside [-180, 180]");
    if (!fixes.empty() && g.t_ns <= fixes.back().t_ns) r.fail("t_ns does not increase");
    g.fix_valid = true;
    g.quality = GpsQuality::kGps;
    fixes.push_back(g);
  }
  if (fixes.empty()) throw TrajectoryFileError(file, 0, "no fixes in file");
  return fixes;
}

void writeGpsFixes(const std::vector<GpsFix>& fixes, const std::filesystem::path& file) {
  auto out = openForWriting(file);
  out << "# t_ns,latitude_deg,longitude_deg,altitude_m\n";
  for (const auto& g : fixes)
    if (g.fix_valid)
      out << g.t_ns << ',' << num(g.latitude_deg) << ',' << num(g.longitude_deg) << ',' << num(g.altitude_m) << '\n';
  finishWriting(out, file);
}

Trajectory gpsFixesToEnu(const std::vector<GpsFix>& fixes, const std::optional<GeodeticOrigin>& origin,
                         const std::string& source, GpsConversionReport* report) {
  Trajectory traj;
  traj.source = source;
  traj.has_orientation = false;
  GpsConversionReport rep;
  std::optional<GeographicLib::LocalCartesian> enu;
  if (origin) enu.emplace(origin->latitude_deg, origin->longitude_deg, origin->altitude_m);
  for (const auto& g : fixes) {
    if (!g.fix_valid || !g.valid() || (!traj.poses.empty() && g.t_ns <= traj.poses.back().t_ns)) {
      ++rep.skipped_invalid;
      continue;
    }
    if (!enu) enu.emplace(g.latitude_deg, g.longitude_deg, g.altitude_m);
    StampedPose p;
    p.t_ns = g.t_ns;
    enu->Forward(g.latitude_deg, g.longitude_deg, g.altitude_m, p.p_body_in_world_m.x(), p.p_body_in_world_m.y(),
                 p.p_body_in_world_m.z());
    traj.poses.push_back(p);
    ++rep.used;
  }
  if (report != nullptr) *report = rep;
  return traj;
}

Trajectory readTrajectory(const std::filesystem::path& file, TrajectoryFormat format,
                          const std::optional<std::filesystem::path>& times_file,
                          const std::optional<GeodeticOrigin>& origin) {
  if (times_file && format != TrajectoryFormat::kKitti)
    throw std::invalid_argument("a times file is only used with the KITTI format, not " + std::string(toString(format)));
  switch (format) {
    case TrajectoryFormat::kTum: return readTum(file);
    case TrajectoryFormat::kKitti: return readKitti(file, times_file);
    case TrajectoryFormat::kEuroc: return readEurocGroundTruth(file);
    case TrajectoryFormat::kGps: {
      GpsConversionReport rep;
      auto traj = gpsFixesToEnu(readGpsFixes(file), origin, file.string(), &rep);
      if (traj.poses.empty()) throw TrajectoryFileError(file, 0, "no valid fix");
      return traj;
    }
  }
  throw std::invalid_argument("unknown trajectory format");
}

}  // namespace tamar::eval
