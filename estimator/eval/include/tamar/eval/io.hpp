// Trajectory file readers and writers: TUM, KITTI (+ times file), EuRoC ground-truth CSV, and GPS
// fixes in WGS84 (our CSV) converted to a local ENU frame with GeographicLib::LocalCartesian.
//
// Every reader throws TrajectoryFileError naming the file and the 1-based line with the reason
// (wrong column count, a field that is not a number, NaN/inf, a non-unit quaternion, a rotation
// that is not orthonormal, a timestamp that goes back in time; a repeated timestamp is kept and
// counted in Trajectory::repeated_timestamps, as evo keeps it). Nothing is silently skipped:
// comment lines ('#') and blank lines are the only lines ignored.
#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "tamar/estimator/messages.hpp"
#include "tamar/eval/trajectory.hpp"

namespace tamar::eval {

/// A bad trajectory file: what() reads "<file>:<line>: <reason>" (line 0 = the file as a whole).
class TrajectoryFileError : public std::runtime_error {
 public:
  TrajectoryFileError(const std::filesystem::path& file, std::size_t line, const std::string& reason);
  const std::filesystem::path& file() const { return file_; }
  std::size_t line() const { return line_; }

 private:
  std::filesystem::path file_;
  std::size_t line_;
};

enum class TrajectoryFormat {
  kTum,    ///< `t x y z qx qy qz qw`, t in seconds
  kKitti,  ///< 12 numbers per line: the 3x4 row-major [R | p]; times (s) in a separate file
  kEuroc,  ///< EuRoC ground-truth CSV: `t_ns, px, py, pz, qw, qx, qy, qz, ...` with a header
  kGps,    ///< our GPS CSV: `t_ns, latitude_deg, longitude_deg, altitude_m` (WGS84, ellipsoidal)
};
std::string_view toString(TrajectoryFormat f);
/// "tum", "kitti", "euroc", "gps"; throws std::invalid_argument naming the text otherwise.
TrajectoryFormat trajectoryFormatFromString(std::string_view text);

/// Guesses the format from the first data line: 8 numbers -> TUM, 12 -> KITTI, comma-separated
/// with >= 8 fields -> EuRoC, a header naming latitude -> GPS. Throws TrajectoryFileError when it
/// cannot tell.
TrajectoryFormat detectTrajectoryFormat(const std::filesystem::path& file);

Trajectory readTum(const std::filesystem::path& file);
void writeTum(const Trajectory& traj, const std::filesystem::path& file);

/// KITTI poses; with `times_file` the poses get its timestamps (one per line, seconds), without
/// it `has_timestamps` is false and evaluation pairs poses by index (as evo's `kitti` mode does).
Trajectory readKitti(const std::filesystem::path& poses_file,
                     const std::optional<std::filesystem::path>& times_file = std::nullopt);
void writeKitti(const Trajectory& traj, const std::filesystem::path& poses_file,
                const std::optional<std::filesystem::path>& times_file = std::nullopt);

/// EuRoC ground truth (`mav0/state_groundtruth_estimate0/data.csv`, or `gt0/data.csv`): the first
/// 8 columns are used; further columns (velocity, biases) are checked to be numbers and ignored.
Trajectory readEurocGroundTruth(const std::filesystem::path& file);
void writeEurocGroundTruth(const Trajectory& traj, const std::filesystem::path& file);

/// GPS fixes from our CSV (header line, then `t_ns,latitude_deg,longitude_deg,altitude_m`).
/// Latitude outside [-90, 90] or longitude outside [-180, 180] is an error naming the line.
std::vector<GpsFix> readGpsFixes(const std::filesystem::path& file);
void writeGpsFixes(const std::vector<GpsFix>& fixes, const std::filesystem::path& file);

/// The geodetic origin of a local ENU frame (WGS84; height ellipsoidal).
struct GeodeticOrigin {
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double altitude_m = 0.0;
};

/// What the GPS conversion did with the fixes it was given.
struct GpsConversionReport {
  std::size_t used = 0;
  std::size_t skipped_invalid = 0;  ///< fix_valid == false or GpsFix::valid() failed
};

/// Converts fixes to positions in the local ENU frame at `origin` (GeographicLib::LocalCartesian;
/// x east, y north, z up). Fixes that are not valid are skipped and counted in `report`; without
/// an origin the first used fix is the origin. The result has no orientation.
Trajectory gpsFixesToEnu(const std::vector<GpsFix>& fixes, const std::optional<GeodeticOrigin>& origin,
                         const std::string& source, GpsConversionReport* report = nullptr);

/// Reads any supported format (GPS fixes are converted with gpsFixesToEnu and `origin`).
Trajectory readTrajectory(const std::filesystem::path& file, TrajectoryFormat format,
                          const std::optional<std::filesystem::path>& times_file = std::nullopt,
                          const std::optional<GeodeticOrigin>& origin = std::nullopt);

}  // namespace tamar::eval
