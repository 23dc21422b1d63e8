// Recording and replay. A recording folder holds:
//   mav0/cam0/data.csv + data/<t_ns>.png     EuRoC camera (frames as delivered, lossless PNG)
//   mav0/imu0/data.csv                        EuRoC IMU (ns, gyro rad/s xyz, accel m/s^2 xyz, imu frame)
//   mav0/gps0/data.csv                        our extension (docs/hil.md): ns, fix_valid, quality,
//                                             lat deg, lon deg, alt m, sog m/s, cog deg, hdop, sats
//   raw/siimu02.bin + .idx                    the SiIMU02 bytes as read, "arrival_ns offset length" per read
//   raw/nmea.txt + .idx                       the NMEA text as read, same index
//   recording.json                            sequence counters and source counters (nothing lost)
// The raw streams replay through the very same drivers (file:raw/siimu02.bin).
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "tamar/hil/sources.hpp"

namespace tamar::hil {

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

class Recorder {
 public:
  /// Creates the folder layout under `dir` (existing files are overwritten). Throws
  /// std::runtime_error naming the path when it cannot write.
  explicit Recorder(const std::filesystem::path& dir);
  ~Recorder();
  void writeImu(const ImuSample& s);
  void writeGps(const GpsFix& f);
  void writeFrame(const CameraFrame& f);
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
  std::ofstream imu_, gps_, cam_;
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
