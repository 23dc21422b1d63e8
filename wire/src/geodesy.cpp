#include "tamar/wire/geodesy.hpp"

#include <GeographicLib/LocalCartesian.hpp>
#include <cmath>
#include <stdexcept>

namespace tamar::wire {

void GeodeticPoint::validate() const {
  if (!std::isfinite(latitude_deg) || std::fabs(latitude_deg) > 90.0)
    throw std::invalid_argument("GeodeticPoint.latitude_deg: must be within [-90, 90]");
  if (!std::isfinite(longitude_deg) || std::fabs(longitude_deg) > 180.0)
    throw std::invalid_argument("GeodeticPoint.longitude_deg: must be within [-180, 180]");
  if (!std::isfinite(height_m) || std::fabs(height_m) > 10000.0)
    throw std::invalid_argument("GeodeticPoint.height_m: must be within +-10 km");
}

struct LocalTangentPlane::Impl {
  GeographicLib::LocalCartesian lc;
};

LocalTangentPlane::LocalTangentPlane(const GeodeticPoint& origin) : origin_(origin) {
  origin.validate();
  impl_ = std::make_unique<Impl>(Impl{GeographicLib::LocalCartesian(origin.latitude_deg, origin.longitude_deg,
                                                                    origin.height_m)});
}
LocalTangentPlane::~LocalTangentPlane() = default;
LocalTangentPlane::LocalTangentPlane(const LocalTangentPlane& o)
    : origin_(o.origin_), impl_(std::make_unique<Impl>(*o.impl_)) {}
LocalTangentPlane& LocalTangentPlane::operator=(const LocalTangentPlane& o) {
  if (this != &o) {
    origin_ = o.origin_;
    impl_ = std::make_unique<Impl>(*o.impl_);
  }
  return *this;
}

Eigen::Vector3d LocalTangentPlane::toEnu(const GeodeticPoint& p) const {
  Eigen::Vector3d e;
  impl_->lc.Forward(p.latitude_deg, p.longitude_deg, p.height_m, e.x(), e.y(), e.z());
  return e;
}

GeodeticPoint LocalTangentPlane::toWgs84(const Eigen::Vector3d& p) const {
  GeodeticPoint g;
  impl_->lc.Reverse(p.x(), p.y(), p.z(), g.latitude_deg, g.longitude_deg, g.height_m);
  return g;
}

}  // namespace tamar::wire
