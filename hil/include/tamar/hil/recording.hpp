// Recording and replay. A recording folder holds:
//   mav0/cam0/data.csv + data/<t_ns>.png     EuRoC camera (frames as delivered, lossless PNG)
//   mav0/imu0/data.csv                        EuRoC IMU (ns, gyro rad/s xyz, accel m/s^2 xyz, imu frame)
//   mav0/gps0/data.csv                        our extension (docs/hil.md): ns, fix_valid, quality,
//                                             lat deg, lon deg, alt m, sog m/s, cog deg, hdop, sats
//   raw/siimu02.bin + .idx                    the SiIMU02 bytes as read, "arrival_ns offset length" per read
//   raw/nmea.txt + .idx                       the NMEA text as read, same index
//   recording.json                            sequence counters and source counters (nothing lost), world origin
//   arrival.csv                               "stream,t_ns,arrival_ns" per message, in the order the
//                                             estimator got them (replay reproduces that order)
//   mav0/cam0/sensor.yaml, mav0/imu0/sensor.yaml  the calibration the live estimator used (when known),
//                                             with EuRoC's keys (T_BS, rate_hz, intrinsics, noise densities)
//   mav0/state_groundtruth_estimate0/data.csv EuRoC ground truth, 17 columns (simulated runs only)
//   kalibr/camchain-imucam.yaml, kalibr/imu.yaml  the same calibration in Kalibr's format
//   tamar/estimator.yaml                      the estimators' tuning (the scenario's estimator: section)
// The raw streams replay through the very same drivers (file:raw/siimu02.bin).
#pragma once

#include <Eigen/Geometry>
#include <climits>
#include <cstdint>
#include <deque>
#include <optional>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "tamar/estimator/camera_model.hpp"
#include "tamar/hil/sources.hpp"
#include "tamar/wire/geodesy.hpp"

namespace tamar::hil {

enum class StreamKind : char { kImu = 'i', kGps = 'g', kCamera = 'c' };
const char* toString(StreamKind s);  ///< "imu", "gps", "cam" (as arrival.csv writes them)

/// One row of arrival.csv: the estimator's next message came from `stream` and had `t_ns`.
struct ArrivalRow {
  StreamKind stream = StreamKind::kImu;
  TimeNs t_ns = 0;
  std::optional<TimeNs> arrival_ns;  ///< host CLOCK_MONOTONIC when its reader got it (live only)
};
constexpr TimeNs kArrivalUnknown = INT64_MIN;

/// Appends a raw byte stream and its "arrival_ns offset length" index.
class RawStreamWriter {
 public:
  explicit RawStreamWriter(const std::filesystem::path& data_path);
  void write(const std::uint8_t* data, std::size_t n, TimeNs arrival_ns);
  std::uint64_t bytes() const { return offset_; }
  std::uint64_t chunks() const { return chunks_; }

 private:
  std::ofstream data_, index_;
  std::uint64_t offset_ = 0, chunks_ = 0;
};

/// One row of a raw stream's index: `length` bytes at `offset` of the data file, read at `arrival_ns`.
struct RawChunk {
  TimeNs arrival_ns = 0;
  std::size_t offset = 0, length = 0;
};

/// Reads `idx_path` (as RawStreamWriter writes it) as untrusted input: every row must be three
/// signed decimal integers, offset and length >= 0, inside a data file of `data_bytes`, chunks in
/// file order without overlap, arrival times >= 0 and non-decreasing. Throws std::runtime_error
/// naming the file, the line and what is wrong; never reads outside the data.
std::vector<RawChunk> readRawStreamIndex(const std::filesystem::path& idx_path, std::uint64_t data_bytes);

/// The IMU's noise model, as EuRoC's imu0/sensor.yaml and Kalibr's imu.yaml state it.
struct ImuNoiseModel {
  double rate_hz = 0.0;
  double gyroscope_noise_density = 0.0;      ///< rad/s/sqrt(Hz)
  double gyroscope_random_walk = 0.0;        ///< rad/s^2/sqrt(Hz)
  double accelerometer_noise_density = 0.0;  ///< m/s^2/sqrt(Hz)
  double accelerometer_random_walk = 0.0;    ///< m/s^3/sqrt(Hz)
};

/// One row of EuRoC's state_groundtruth_estimate0: the IMU (EuRoC's body S) in the world (R).
struct GroundTruthRow {
  TimeNs t_ns = 0;
  Eigen::Vector3d p_imu_in_world_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_world_imu = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_imu_in_world_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();   ///< imu frame
  Eigen::Vector3d accel_bias_mps2 = Eigen::Vector3d::Zero();   ///< imu frame
};

class Recorder {
 public:
  /// Creates the folder layout under `dir` (existing files are overwritten). Throws
  /// std::runtime_error naming the path when it cannot write.
  explicit Recorder(const std::filesystem::path& dir);
  ~Recorder();
  /// Each also appends a row to arrival.csv (the order of these calls is the dispatch order).
  void writeImu(const ImuSample& s, TimeNs arrival_ns = kArrivalUnknown);
  void writeGps(const GpsFix& f, TimeNs arrival_ns = kArrivalUnknown);
  void writeFrame(const CameraFrame& f, TimeNs arrival_ns = kArrivalUnknown);
  /// The world ENU origin the session used (recording.json "world_origin"), so replay uses it too.
  void setWorldOrigin(const wire::GeodeticPoint& origin) { origin_ = origin; }
  /// Where the live estimator's options came from (recording.json "calibration"): "sim:SCENARIO"
  /// with its overrides (replay rebuilds the very same options), or a folder.
  void setCalibrationSource(const std::string& source, const std::vector<std::string>& overrides = {}) {
    calibration_source_ = source;
    calibration_overrides_ = overrides;
  }
  /// EuRoC sensor.yaml for cam0 (resolution, pinhole intrinsics, radial-tangential distortion,
  /// T_BS = T_body_cam) and imu0 (T_BS = T_body_imu, rate and noise), and the same in Kalibr's
  /// kalibr/camchain-imucam.yaml (T_cam_imu) and kalibr/imu.yaml; numbers round-trip exactly.
  void writeCalibration(const PinholeRadtan& camera, double camera_rate_hz, const Eigen::Isometry3d& T_body_cam,
                        const Eigen::Isometry3d& T_body_imu, const ImuNoiseModel& imu);
  /// Copies DIR/mav0/{cam0,imu0}/sensor.yaml and DIR/kalibr/*.yaml of a folder (those that exist).
  void copyCalibration(const std::filesystem::path& euroc_dir);
  /// tamar/estimator.yaml: the estimators' tuning as YAML text (replay reads it back).
  void writeEstimatorOptions(const std::string& yaml_text);
  /// Appends a row to mav0/state_groundtruth_estimate0/data.csv (created on the first row).
  void writeGroundTruth(const GroundTruthRow& row);
  void writeRawImu(const std::uint8_t* data, std::size_t n, TimeNs arrival_ns);
  void writeRawNmea(const std::uint8_t* data, std::size_t n, TimeNs arrival_ns);
  /// Writes recording.json: sequence counters and the given per-source counters. Idempotent.
  void finish(const std::vector<std::pair<std::string, SourceCounters>>& sources = {});

  std::uint64_t imuRows() const { return imu_rows_; }
  std::uint64_t gpsRows() const { return gps_rows_; }
  std::uint64_t frameRows() const { return frame_rows_; }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  void arrival(StreamKind s, TimeNs t_ns, TimeNs arrival_ns);
  std::ofstream imu_, gps_, cam_, arrival_, truth_;
  std::optional<wire::GeodeticPoint> origin_;
  std::string calibration_source_;
  std::vector<std::string> calibration_overrides_;
  bool finished_ = false;
  std::unique_ptr<RawStreamWriter> raw_imu_, raw_nmea_;
  std::mutex raw_mutex_;
  std::uint64_t imu_rows_ = 0, gps_rows_ = 0, frame_rows_ = 0;
  std::uint64_t imu_seq_gaps_ = 0, frame_id_gaps_ = 0;
  std::uint64_t last_imu_seq_ = 0, last_frame_id_ = 0;
  bool have_imu_ = false, have_frame_ = false;
};

/// A EuRoC/ASL folder (ours, or the dataset's): `DIR/mav0/{cam0,imu0,gps0}`. Missing channels are
/// empty; malformed rows throw std::runtime_error naming file and line.
struct EurocLog {
  std::filesystem::path root;  ///< the folder holding mav0/
  std::vector<ImuSample> imu;
  std::vector<GpsFix> gps;
  struct FrameRef {
    TimeNs t_ns;
    std::filesystem::path png;
  };
  std::vector<FrameRef> frames;
  bool has_groundtruth = false;
  std::vector<GroundTruthRow> groundtruth;         ///< state_groundtruth_estimate0 (EuRoC's 17 columns)
  std::vector<ArrivalRow> arrival;                 ///< arrival.csv (our live recordings), else empty
  std::optional<wire::GeodeticPoint> world_origin;  ///< recording.json "world_origin", when recorded
  std::string calibration_source;                  ///< recording.json "calibration" (empty when absent)
  std::vector<std::string> calibration_overrides;
  /// Rows skipped, per channel: a value that is not finite (NaN, inf), or a timestamp that does
  /// not increase. Counted (the log sources report them as corrupt), never passed on.
  struct Rejected {
    std::uint64_t non_finite = 0, out_of_order = 0;
    std::string first;  ///< "data.csv:LINE: why" of the first one
  };
  Rejected imu_rejected, gps_rejected, frames_rejected;
};
EurocLog loadEurocLog(const std::filesystem::path& dir);

/// `log:DIR` sources.
class LogImuSource : public ImuSource {
 public:
  explicit LogImuSource(std::shared_ptr<const EurocLog> log) : log_(std::move(log)) {}
  std::string describe() const override { return "log:" + log_->root.string() + " (imu0)"; }
  ReadStatus next(ImuSample& out, int timeout_ms) override;
  SourceCounters counters() const override;

 private:
  std::shared_ptr<const EurocLog> log_;
  std::size_t i_ = 0;
};

class LogGpsSource : public GpsSource {
 public:
  explicit LogGpsSource(std::shared_ptr<const EurocLog> log) : log_(std::move(log)) {}
  std::string describe() const override { return "log:" + log_->root.string() + " (gps0)"; }
  ReadStatus next(GpsFix& out, int timeout_ms) override;
  SourceCounters counters() const override;

 private:
  std::shared_ptr<const EurocLog> log_;
  std::size_t i_ = 0;
};

class LogCameraSource : public CameraSource {
 public:
  explicit LogCameraSource(std::shared_ptr<const EurocLog> log) : log_(std::move(log)) {}
  std::string describe() const override { return "log:" + log_->root.string() + " (cam0)"; }
  /// Reads the PNG (unchanged: grey stays CV_8UC1); an unreadable image throws naming the file.
  ReadStatus next(CameraFrame& out, int timeout_ms) override;
  SourceCounters counters() const override;

 private:
  std::shared_ptr<const EurocLog> log_;
  std::size_t i_ = 0;
};

}  // namespace tamar::hil
