// Local ENU tangent plane at a WGS84 origin (GeographicLib LocalCartesian): world <-> WGS84.
#pragma once

#include <Eigen/Core>
#include <memory>

namespace tamar::wire {

/// A WGS84 position: latitude, longitude (deg), height above the ellipsoid (m).
struct GeodeticPoint {
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double height_m = 0.0;
  void validate() const;  ///< throws std::invalid_argument naming the field
};

/// The world frame of docs/conventions.md: x east, y north, z up, origin at `origin`.
class LocalTangentPlane {
 public:
  explicit LocalTangentPlane(const GeodeticPoint& origin);
  ~LocalTangentPlane();
  LocalTangentPlane(const LocalTangentPlane& other);
  LocalTangentPlane& operator=(const LocalTangentPlane& other);

  Eigen::Vector3d toEnu(const GeodeticPoint& p) const;
  GeodeticPoint toWgs84(const Eigen::Vector3d& p_in_world_m) const;
  const GeodeticPoint& origin() const { return origin_; }

 private:
  struct Impl;
  GeodeticPoint origin_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tamar::wire
