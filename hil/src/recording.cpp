#include "tamar/hil/recording.hpp"

#include <algorithm>
#include <charconv>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <stdexcept>

namespace tamar::hil {

namespace fs = std::filesystem;

namespace {
std::ofstream openOut(const fs::path& p, std::ios::openmode mode = std::ios::out) {
  std::ofstream f(p, mode);
  if (!f) throw std::runtime_error("recording: cannot write '" + p.string() + "'");
  return f;
}
void makeDirs(const fs::path& p) {
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec) throw std::runtime_error("recording: cannot create '" + p.string() + "': " + ec.message());
}
std::string fmt17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);  // round-trips a double exactly
  return b;
}
}  // namespace

RawStreamWriter::RawStreamWriter(const fs::path& data_path)
    : data_(openOut(data_path, std::ios::binary)), index_(openOut(data_path.string() + ".idx")) {
  index_ << "# arrival_ns offset length (host CLOCK_MONOTONIC; bytes of " << data_path.filename().string() << ")\n";
}

void RawStreamWriter::write(const std::uint8_t* data, std::size_t n, TimeNs arrival_ns) {
  data_.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n));
  index_ << arrival_ns << ' ' << offset_ << ' ' << n << '\n';
  offset_ += n;
  ++chunks_;
  data_.flush();
  index_.flush();
}

namespace {
/// A whole-token signed decimal integer (no sign tricks: "-5" stays negative, "1e3" or "5x" fail).
bool parseInt64(const std::string& token, std::int64_t& out) {
  const char* end = token.data() + token.size();
  const auto r = std::from_chars(token.data(), end, out);
  return r.ec == std::errc() && r.ptr == end;
}
}  // namespace

std::vector<RawChunk> readRawStreamIndex(const fs::path& idx_path, std::uint64_t data_bytes) {
  std::ifstream in(idx_path);
  if (!in) throw std::runtime_error(idx_path.string() + ": cannot open the index");
  std::vector<RawChunk> chunks;
  std::string line;
  int line_no = 0;
  std::int64_t end_prev = 0, arrival_prev = 0;
  const auto size = static_cast<std::int64_t>(std::min<std::uint64_t>(data_bytes, INT64_MAX));
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    auto bad = [&](const std::string& why) {
      return std::runtime_error(idx_path.string() + ":" + std::to_string(line_no) + ": " + why);
    };
    std::istringstream ls(line);
    std::string tok[3], extra;
    if (!(ls >> tok[0] >> tok[1] >> tok[2]) || (ls >> extra)) throw bad("expected 'arrival_ns offset length'");
    std::int64_t v[3];
    for (int k = 0; k < 3; ++k)
      if (!parseInt64(tok[k], v[k])) throw bad("'" + tok[k] + "' is not an integer");
    const std::int64_t arrival = v[0], offset = v[1], length = v[2];
    if (arrival < 0) throw bad("arrival_ns " + tok[0] + " is negative");
    if (offset < 0 || length < 0) throw bad("offset and length must be >= 0");
    if (offset > size || length > size - offset)  // no overflow: both terms are in [0, size]
      throw bad("bytes [" + tok[1] + ", +" + tok[2] + ") are outside the " + std::to_string(size) + "-byte data file");
    if (offset < end_prev) throw bad("offset " + tok[1] + " overlaps or precedes the previous chunk (ends at " +
                                     std::to_string(end_prev) + ")");
    if (arrival < arrival_prev) throw bad("arrival_ns " + tok[0] + " goes back in time");
    end_prev = offset + length;
    arrival_prev = arrival;
    chunks.push_back({arrival, static_cast<std::size_t>(offset), static_cast<std::size_t>(length)});
  }
  return chunks;
}

Recorder::Recorder(const fs::path& dir) : dir_(dir) {
  makeDirs(dir / "mav0/cam0/data");
  makeDirs(dir / "mav0/imu0");
  makeDirs(dir / "mav0/gps0");
  makeDirs(dir / "raw");
  imu_ = openOut(dir / "mav0/imu0/data.csv");
  imu_ << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
          "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  gps_ = openOut(dir / "mav0/gps0/data.csv");
  gps_ << "#timestamp [ns],fix_valid,quality,latitude [deg],longitude [deg],altitude [m],speed_over_ground [m s^-1],"
          "course_over_ground [deg],hdop,satellites\n";
  cam_ = openOut(dir / "mav0/cam0/data.csv");
  cam_ << "#timestamp [ns],filename\n";
  arrival_ = openOut(dir / "arrival.csv");
  arrival_ << "# stream,t_ns,arrival_ns: every message in the order the estimator got it (arrival_ns on host "
              "CLOCK_MONOTONIC, empty when not known); tamar replay follows this order\n";
}

const char* toString(StreamKind s) {
  switch (s) {
    case StreamKind::kImu: return "imu";
    case StreamKind::kGps: return "gps";
    case StreamKind::kCamera: return "cam";
  }
  return "?";
}

Recorder::~Recorder() {
  try {
    if (!finished_) finish();
  } catch (...) {
  }
}

void Recorder::arrival(StreamKind s, TimeNs t_ns, TimeNs arrival_ns) {
  arrival_ << toString(s) << ',' << t_ns << ',';
  if (arrival_ns != kArrivalUnknown) arrival_ << arrival_ns;
  arrival_ << '\n';
}

namespace {
void writeTbs(std::ostream& f, const Eigen::Isometry3d& T) {
  f << "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) f << fmt17(T.matrix()(r, c)) << (r == 3 && c == 3 ? "]\n" : ", ");
}
}  // namespace

namespace {
void matrixRows(std::ostream& f, const Eigen::Matrix4d& T, const char* indent) {
  for (int r = 0; r < 4; ++r) {
    f << indent << "- [";
    for (int c = 0; c < 4; ++c) f << fmt17(T(r, c)) << (c == 3 ? "]\n" : ", ");
  }
}
}  // namespace

void Recorder::writeCalibration(const PinholeRadtan& camera, double camera_rate_hz, const Eigen::Isometry3d& T_body_cam,
                                const Eigen::Isometry3d& T_body_imu, const ImuNoiseModel& imu) {
  {
    auto f = openOut(dir_ / "mav0/cam0/sensor.yaml");
    f << "%YAML:1.0\n# Written by tamar: the calibration the estimator used (body = boat body, FLU).\n"
         "sensor_type: camera\ncomment: camera (T_BS = T_body_cam)\n\n";
    writeTbs(f, T_body_cam);
    f << "\nrate_hz: " << fmt17(camera_rate_hz) << "\nresolution: [" << camera.width_px << ", " << camera.height_px
      << "]\ncamera_model: pinhole\nintrinsics: [" << fmt17(camera.fx_px) << ", " << fmt17(camera.fy_px) << ", "
      << fmt17(camera.cx_px) << ", " << fmt17(camera.cy_px) << "] #fu, fv, cu, cv\n"
      << "distortion_model: radial-tangential\ndistortion_coefficients: [" << fmt17(camera.k1) << ", "
      << fmt17(camera.k2) << ", " << fmt17(camera.p1) << ", " << fmt17(camera.p2) << "]\n";
  }
  {
    auto f = openOut(dir_ / "mav0/imu0/sensor.yaml");
    f << "%YAML:1.0\n# Written by tamar.\nsensor_type: imu\ncomment: IMU (T_BS = T_body_imu, after the axis map M)\n\n";
    writeTbs(f, T_body_imu);
    f << "rate_hz: " << fmt17(imu.rate_hz) << "\n\n# inertial sensor noise model parameters (static)\n"
      << "gyroscope_noise_density: " << fmt17(imu.gyroscope_noise_density) << "     # [ rad / s / sqrt(Hz) ]\n"
      << "gyroscope_random_walk: " << fmt17(imu.gyroscope_random_walk) << "       # [ rad / s^2 / sqrt(Hz) ]\n"
      << "accelerometer_noise_density: " << fmt17(imu.accelerometer_noise_density) << "  # [ m / s^2 / sqrt(Hz) ]\n"
      << "accelerometer_random_walk: " << fmt17(imu.accelerometer_random_walk) << "    # [ m / s^3 / sqrt(Hz) ]\n";
  }
  // Kalibr: the camera-IMU chain (T_cam_imu maps IMU coordinates into the camera's) and the IMU.
  makeDirs(dir_ / "kalibr");
  {
    auto f = openOut(dir_ / "kalibr/camchain-imucam.yaml");
    const Eigen::Matrix4d T_cam_imu = (T_body_cam.inverse() * T_body_imu).matrix();
    f << "# Written by tamar (Kalibr's camchain-imucam format).\ncam0:\n  T_cam_imu:\n";
    matrixRows(f, T_cam_imu, "  ");
    f << "  cam_overlaps: []\n  camera_model: pinhole\n  distortion_coeffs: [" << fmt17(camera.k1) << ", "
      << fmt17(camera.k2) << ", " << fmt17(camera.p1) << ", " << fmt17(camera.p2)
      << "]\n  distortion_model: radtan\n  intrinsics: [" << fmt17(camera.fx_px) << ", " << fmt17(camera.fy_px)
      << ", " << fmt17(camera.cx_px) << ", " << fmt17(camera.cy_px) << "]\n  resolution: [" << camera.width_px << ", "
      << camera.height_px << "]\n  rostopic: /cam0/image_raw\n  timeshift_cam_imu: 0.0\n";
  }
  auto f = openOut(dir_ / "kalibr/imu.yaml");
  f << "# Written by tamar (Kalibr's imu format).\nimu0:\n  T_i_b:\n";
  matrixRows(f, Eigen::Matrix4d::Identity(), "  ");
  f << "  accelerometer_noise_density: " << fmt17(imu.accelerometer_noise_density)
    << "\n  accelerometer_random_walk: " << fmt17(imu.accelerometer_random_walk)
    << "\n  gyroscope_noise_density: " << fmt17(imu.gyroscope_noise_density)
    << "\n  gyroscope_random_walk: " << fmt17(imu.gyroscope_random_walk)
    << "\n  model: calibrated\n  rostopic: /imu0\n  time_offset: 0.0\n  update_rate: " << fmt17(imu.rate_hz) << "\n";
}

void Recorder::copyCalibration(const fs::path& euroc_dir) {
  for (const char* s : {"mav0/cam0/sensor.yaml", "mav0/imu0/sensor.yaml", "kalibr/camchain-imucam.yaml", "kalibr/imu.yaml"}) {
    const fs::path from = euroc_dir / s;
    if (!fs::exists(from)) continue;
    makeDirs((dir_ / s).parent_path());
    std::error_code ec;
    fs::copy_file(from, dir_ / s, fs::copy_options::overwrite_existing, ec);
    if (ec) throw std::runtime_error("recording: cannot copy '" + from.string() + "': " + ec.message());
  }
}

void Recorder::writeEstimatorOptions(const std::string& yaml_text) {
  makeDirs(dir_ / "tamar");
  auto f = openOut(dir_ / "tamar/estimator.yaml");
  f << "# The estimators' tuning this log was estimated with (a scenario's estimator: section).\n" << yaml_text << '\n';
}

void Recorder::writeGroundTruth(const GroundTruthRow& g) {
  if (!truth_.is_open()) {
    makeDirs(dir_ / "mav0/state_groundtruth_estimate0");
    truth_ = openOut(dir_ / "mav0/state_groundtruth_estimate0/data.csv");
    truth_ << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
              "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
              "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
    auto y = openOut(dir_ / "mav0/state_groundtruth_estimate0/sensor.yaml");
    y << "%YAML:1.0\n# Written by tamar: the simulator's truth of the IMU (S) in the world ENU frame (R).\n"
         "sensor_type: visual-inertial\ncomment: simulated ground truth\n\n";
    writeTbs(y, Eigen::Isometry3d::Identity());
  }
  const Eigen::Quaterniond q = g.q_world_imu.normalized();
  truth_ << g.t_ns;
  for (int i = 0; i < 3; ++i) truth_ << ',' << fmt17(g.p_imu_in_world_m[i]);
  truth_ << ',' << fmt17(q.w()) << ',' << fmt17(q.x()) << ',' << fmt17(q.y()) << ',' << fmt17(q.z());
  for (const Eigen::Vector3d* v : {&g.v_imu_in_world_mps, &g.gyro_bias_radps, &g.accel_bias_mps2})
    for (int i = 0; i < 3; ++i) truth_ << ',' << fmt17((*v)[i]);
  truth_ << '\n';
}

void Recorder::writeImu(const ImuSample& s, TimeNs arrival_ns) {
  arrival(StreamKind::kImu, s.t_ns, arrival_ns);
  if (have_imu_ && s.sequence != last_imu_seq_ + 1) ++imu_seq_gaps_;
  have_imu_ = true;
  last_imu_seq_ = s.sequence;
  imu_ << s.t_ns;
  for (int i = 0; i < 3; ++i) imu_ << ',' << fmt17(s.gyro_radps[i]);
  for (int i = 0; i < 3; ++i) imu_ << ',' << fmt17(s.accel_mps2[i]);
  imu_ << '\n';
  ++imu_rows_;
}

void Recorder::writeGps(const GpsFix& f, TimeNs arrival_ns) {
  arrival(StreamKind::kGps, f.t_ns, arrival_ns);
  gps_ << f.t_ns << ',' << (f.fix_valid ? 1 : 0) << ',' << static_cast<int>(f.quality) << ',' << fmt17(f.latitude_deg)
       << ',' << fmt17(f.longitude_deg) << ',' << fmt17(f.altitude_m) << ',' << fmt17(f.speed_over_ground_mps) << ','
       << fmt17(f.course_over_ground_deg) << ',' << fmt17(f.hdop) << ',' << f.satellites << '\n';
  ++gps_rows_;
}

void Recorder::writeFrame(const CameraFrame& f, TimeNs arrival_ns) {
  arrival(StreamKind::kCamera, f.t_ns, arrival_ns);
  if (have_frame_ && f.frame_id != last_frame_id_ + 1) ++frame_id_gaps_;
  have_frame_ = true;
  last_frame_id_ = f.frame_id;
  const std::string name = std::to_string(f.t_ns) + ".png";
  const fs::path p = dir_ / "mav0/cam0/data" / name;
  if (!cv::imwrite(p.string(), f.image)) throw std::runtime_error("recording: cannot write '" + p.string() + "'");
  cam_ << f.t_ns << ',' << name << '\n';
  ++frame_rows_;
}

void Recorder::writeRawImu(const std::uint8_t* data, std::size_t n, TimeNs arrival_ns) {
  std::lock_guard<std::mutex> lk(raw_mutex_);
  if (!raw_imu_) raw_imu_ = std::make_unique<RawStreamWriter>(dir_ / "raw/siimu02.bin");
  raw_imu_->write(data, n, arrival_ns);
}

void Recorder::writeRawNmea(const std::uint8_t* data, std::size_t n, TimeNs arrival_ns) {
  std::lock_guard<std::mutex> lk(raw_mutex_);
  if (!raw_nmea_) raw_nmea_ = std::make_unique<RawStreamWriter>(dir_ / "raw/nmea.txt");
  raw_nmea_->write(data, n, arrival_ns);
}

void Recorder::finish(const std::vector<std::pair<std::string, SourceCounters>>& sources) {
  finished_ = true;
  imu_.flush();
  if (truth_.is_open()) truth_.flush();
  gps_.flush();
  cam_.flush();
  arrival_.flush();
  nlohmann::json j;
  j["format"] = "tamar-recording-1 (EuRoC layout + gps0 + raw streams, docs/hil.md)";
  j["imu"] = {{"rows", imu_rows_}, {"sequence_gaps", imu_seq_gaps_}, {"last_sequence", last_imu_seq_}};
  j["gps"] = {{"rows", gps_rows_}};
  j["cam"] = {{"rows", frame_rows_}, {"frame_id_gaps", frame_id_gaps_}, {"last_frame_id", last_frame_id_}};
  if (raw_imu_) j["raw_siimu02"] = {{"bytes", raw_imu_->bytes()}, {"reads", raw_imu_->chunks()}};
  if (raw_nmea_) j["raw_nmea"] = {{"bytes", raw_nmea_->bytes()}, {"reads", raw_nmea_->chunks()}};
  if (origin_)
    j["world_origin"] = {{"latitude_deg", origin_->latitude_deg}, {"longitude_deg", origin_->longitude_deg},
                         {"height_m", origin_->height_m}};
  if (!calibration_source_.empty())
    j["calibration"] = {{"source", calibration_source_}, {"overrides", calibration_overrides_}};
  for (const auto& [name, c] : sources)
    j["sources"][name] = {{"delivered", c.delivered}, {"corrupt", c.corrupt},     {"dropped", c.dropped},
                          {"garbage_bytes", c.garbage_bytes}, {"timeouts", c.timeouts}, {"detail", c.detail}};
  auto f = openOut(dir_ / "recording.json");
  f << j.dump(2) << '\n';
}

// ---------------------------------------------------------------- EuRoC reader

namespace {
std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream ss(line);
  while (std::getline(ss, cur, ',')) {
    while (!cur.empty() && (cur.back() == '\r' || cur.back() == ' ')) cur.pop_back();
    out.push_back(cur);
  }
  return out;
}

template <class RowFn>
void readCsv(const fs::path& p, std::size_t min_cols, RowFn fn) {
  std::ifstream f(p);
  if (!f) return;  // channel absent
  std::string line;
  int line_no = 0;
  while (std::getline(f, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#' || line == "\r") continue;
    const auto cols = splitCsv(line);
    try {
      if (cols.size() < min_cols) throw std::invalid_argument("expected " + std::to_string(min_cols) + " columns");
      fn(cols, line_no);
    } catch (const std::exception& e) {
      throw std::runtime_error(p.string() + ":" + std::to_string(line_no) + ": " + e.what());
    }
  }
}

// Whole-field numbers (std::stod would take "5x" as 5). NaN and inf parse: the caller decides.
double number(const std::string& s) {
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size())
    throw std::invalid_argument("'" + s + "' is not a number");
  return v;
}
std::int64_t integer(const std::string& s) {
  std::int64_t v = 0;
  if (!parseInt64(s, v)) throw std::invalid_argument("'" + s + "' is not an integer");
  return v;
}

/// Skips (and counts) a row whose values are not finite or whose stamp does not increase.
bool keepRow(EurocLog::Rejected& rej, const fs::path& p, int line_no, bool finite, TimeNs t_ns,
             std::optional<TimeNs> previous) {
  const char* why = !finite ? "a value is not finite" : (previous && t_ns <= *previous) ? "timestamp does not increase" : nullptr;
  if (!why) return true;
  ++(finite ? rej.out_of_order : rej.non_finite);
  if (rej.first.empty()) rej.first = p.filename().string() + ":" + std::to_string(line_no) + ": " + why;
  return false;
}
}  // namespace

namespace {

void readImuCsv(EurocLog& log, const fs::path& imu_csv) {
  std::uint32_t seq = 0;
  readCsv(imu_csv, 7, [&](const std::vector<std::string>& c, int line_no) {
    ImuSample s;
    s.t_ns = integer(c[0]);
    s.gyro_radps = {number(c[1]), number(c[2]), number(c[3])};
    s.accel_mps2 = {number(c[4]), number(c[5]), number(c[6])};
    const bool finite = s.gyro_radps.allFinite() && s.accel_mps2.allFinite();
    if (!keepRow(log.imu_rejected, imu_csv, line_no, finite, s.t_ns,
                 log.imu.empty() ? std::nullopt : std::optional(log.imu.back().t_ns)))
      return;
    s.sequence = seq++;
    log.imu.push_back(s);
  });
}

void readGpsCsv(EurocLog& log, const fs::path& gps_csv) {
  readCsv(gps_csv, 10, [&](const std::vector<std::string>& c, int line_no) {
    GpsFix f;
    f.t_ns = integer(c[0]);
    f.fix_valid = integer(c[1]) != 0;
    const auto quality = integer(c[2]);
    if (quality < 0 || quality > 9) throw std::invalid_argument("quality " + c[2] + " is not 0-9");
    f.quality = static_cast<GpsQuality>(quality);
    f.latitude_deg = number(c[3]);
    f.longitude_deg = number(c[4]);
    f.altitude_m = number(c[5]);
    f.speed_over_ground_mps = number(c[6]);
    f.course_over_ground_deg = number(c[7]);
    f.hdop = number(c[8]);
    const auto sats = integer(c[9]);
    if (sats < 0 || sats > 99) throw std::invalid_argument("satellites " + c[9] + " is not 0-99");
    f.satellites = static_cast<int>(sats);
    const bool finite = std::isfinite(f.latitude_deg) && std::isfinite(f.longitude_deg) && std::isfinite(f.altitude_m) &&
                        std::isfinite(f.speed_over_ground_mps) && std::isfinite(f.course_over_ground_deg) &&
                        std::isfinite(f.hdop);
    if (!keepRow(log.gps_rejected, gps_csv, line_no, finite, f.t_ns,
                 log.gps.empty() ? std::nullopt : std::optional(log.gps.back().t_ns)))
      return;
    log.gps.push_back(f);
  });
}

void readCameraCsv(EurocLog& log, const fs::path& mav) {
  const fs::path cam_csv = mav / "cam0/data.csv";
  readCsv(cam_csv, 2, [&](const std::vector<std::string>& c, int line_no) {
    const TimeNs t = integer(c[0]);
    if (!keepRow(log.frames_rejected, cam_csv, line_no, true, t,
                 log.frames.empty() ? std::nullopt : std::optional(log.frames.back().t_ns)))
      return;
    log.frames.push_back({t, mav / "cam0/data" / c[1]});
  });
}

void readGroundTruthCsv(EurocLog& log, const fs::path& mav) {
  log.has_groundtruth = fs::exists(mav / "state_groundtruth_estimate0/data.csv");
  readCsv(mav / "state_groundtruth_estimate0/data.csv", 17, [&](const std::vector<std::string>& c, int) {
    GroundTruthRow g;
    g.t_ns = integer(c[0]);
    g.p_imu_in_world_m = {number(c[1]), number(c[2]), number(c[3])};
    g.q_world_imu = Eigen::Quaterniond(number(c[4]), number(c[5]), number(c[6]), number(c[7]));
    g.v_imu_in_world_mps = {number(c[8]), number(c[9]), number(c[10])};
    g.gyro_bias_radps = {number(c[11]), number(c[12]), number(c[13])};
    g.accel_bias_mps2 = {number(c[14]), number(c[15]), number(c[16])};
    if (!g.p_imu_in_world_m.allFinite() || !g.q_world_imu.coeffs().allFinite() || !g.v_imu_in_world_mps.allFinite() ||
        !g.gyro_bias_radps.allFinite() || !g.accel_bias_mps2.allFinite())
      throw std::invalid_argument("a value is not finite");
    log.groundtruth.push_back(g);
  });
}

void readArrivalCsv(EurocLog& log, const fs::path& dir) {
  readCsv(dir / "arrival.csv", 2, [&](const std::vector<std::string>& c, int) {
    ArrivalRow r;
    if (c[0] == "imu") r.stream = StreamKind::kImu;
    else if (c[0] == "gps") r.stream = StreamKind::kGps;
    else if (c[0] == "cam") r.stream = StreamKind::kCamera;
    else throw std::invalid_argument("stream '" + c[0] + "' (expected imu, gps or cam)");
    r.t_ns = integer(c[1]);
    if (c.size() > 2 && !c[2].empty()) r.arrival_ns = integer(c[2]);
    log.arrival.push_back(r);
  });
}

/// recording.json: the world origin and the calibration's source, when recorded.
void readRecordingJson(EurocLog& log, const fs::path& dir) {
  if (std::ifstream jf(dir / "recording.json"); jf) {
    try {
      const auto j = nlohmann::json::parse(jf);
      if (j.contains("world_origin")) {
        const auto& o = j["world_origin"];
        log.world_origin = wire::GeodeticPoint{o.at("latitude_deg").get<double>(), o.at("longitude_deg").get<double>(),
                                              o.at("height_m").get<double>()};
      }
      if (j.contains("calibration")) {
        log.calibration_source = j["calibration"].at("source").get<std::string>();
        log.calibration_overrides = j["calibration"].value("overrides", std::vector<std::string>{});
      }
    } catch (const std::exception& e) {
      throw std::runtime_error((dir / "recording.json").string() + ": " + e.what());
    }
  }
}

}  // namespace

EurocLog loadEurocLog(const fs::path& dir) {
  EurocLog log;
  log.root = dir;
  const fs::path mav = dir / "mav0";
  if (!fs::is_directory(mav)) throw std::runtime_error("log '" + dir.string() + "': no mav0/ folder (EuRoC layout expected)");
  readImuCsv(log, mav / "imu0/data.csv");
  readGpsCsv(log, mav / "gps0/data.csv");
  readCameraCsv(log, mav);
  readGroundTruthCsv(log, mav);
  readArrivalCsv(log, dir);
  readRecordingJson(log, dir);
  return log;
}

ReadStatus LogImuSource::next(ImuSample& out, int) {
  if (i_ >= log_->imu.size()) return ReadStatus::kEnd;
  out = log_->imu[i_++];
  return ReadStatus::kOk;
}
namespace {
void addRejected(SourceCounters& c, const EurocLog::Rejected& r) {
  c.corrupt = r.non_finite + r.out_of_order;
  if (c.corrupt == 0) return;
  c.detail = "rows skipped: " + std::to_string(r.non_finite) + " not finite, " + std::to_string(r.out_of_order) +
             " not increasing in time (first " + r.first + ")";
}
}  // namespace

SourceCounters LogImuSource::counters() const {
  SourceCounters c;
  c.delivered = i_;
  addRejected(c, log_->imu_rejected);
  return c;
}
ReadStatus LogGpsSource::next(GpsFix& out, int) {
  if (i_ >= log_->gps.size()) return ReadStatus::kEnd;
  out = log_->gps[i_++];
  return ReadStatus::kOk;
}
SourceCounters LogGpsSource::counters() const {
  SourceCounters c;
  c.delivered = i_;
  addRejected(c, log_->gps_rejected);
  return c;
}
ReadStatus LogCameraSource::next(CameraFrame& out, int) {
  if (i_ >= log_->frames.size()) return ReadStatus::kEnd;
  const auto& r = log_->frames[i_];
  CameraFrame f;
  f.t_ns = r.t_ns;
  f.frame_id = i_;
  f.image = cv::imread(r.png.string(), cv::IMREAD_UNCHANGED);
  if (f.image.empty()) throw std::runtime_error("log: cannot read image '" + r.png.string() + "'");
  ++i_;
  out = std::move(f);
  return ReadStatus::kOk;
}
SourceCounters LogCameraSource::counters() const {
  SourceCounters c;
  c.delivered = i_;
  addRejected(c, log_->frames_rejected);
  return c;
}

}  // namespace tamar::hil
