// A planar Catmull-Rom spline through a sequence of points, with its arc length computed by
// adaptive Gauss-Legendre quadrature and inverted by safeguarded Newton iteration, so that a
// point can be taken at a given fraction u of the total length (the paper's eq. 17-18).
//
// Written by hand: Eigen's Splines module fits B-splines, not interpolating Catmull-Rom curves,
// and no Debian package offers arc-length reparametrisation.
//
// Parametrisation: the knots are t_{i+1} = t_i + |P_{i+1} - P_i|^alpha (Barry-Goldman); alpha = 0
// is the uniform Catmull-Rom curve of Catmull & Rom (1974), 0.5 the centripetal one (no cusps or
// self-intersections within a segment, the default), 1 the chordal one. Each segment is the cubic
// Hermite curve between P_i and P_{i+1} with the non-uniform Catmull-Rom tangents; the end
// segments use phantom points reflected through the end points. The global parameter
// t in [0, 1] maps segment i to [i/m, (i+1)/m].
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <vector>

namespace tamar::eval {

struct CatmullRomOptions {
  double alpha = 0.5;                  ///< knot exponent in [0, 1]
  double min_point_spacing_m = 1e-6;   ///< points closer than this to the previous kept one are dropped
  /// Arc-length tolerance per segment, relative to that segment's length. Relative, so that a
  /// 1000 km segment (a far-off fix) is integrated to the same digits as a 1 m one: an absolute
  /// tolerance below the round-off of a long segment can never be met.
  double quadrature_relative_tolerance = 1e-10;
  /// Most Gauss-Legendre panels one arc-length integral may use; past it the best estimate is
  /// kept. Bounds the work on hostile input (cusps, huge coordinates) whatever the tolerance.
  std::size_t max_quadrature_panels = 4096;

  void validate() const;
};

class CatmullRomSpline {
 public:
  /// Throws std::invalid_argument when fewer than 2 distinct points remain.
  explicit CatmullRomSpline(const std::vector<Eigen::Vector2d>& points, const CatmullRomOptions& options = {});

  std::size_t segmentCount() const { return segments_.size(); }
  /// Input points dropped because they repeated the previous point (a stationary vehicle).
  std::size_t droppedPoints() const { return dropped_; }
  /// The points the spline interpolates (after dropping repeats).
  const std::vector<Eigen::Vector2d>& points() const { return points_; }

  /// Position and first derivative at global parameter t in [0, 1] (clamped).
  Eigen::Vector2d position(double t) const;
  Eigen::Vector2d derivative(double t) const;

  /// Total arc length (m).
  double length() const { return cumulative_.back(); }
  /// Arc length from t = 0 to t (eq. 17/18: s(t) = integral of |c'(tau)| dtau).
  double arcLength(double t) const;
  /// The t with arcLength(t) = s (s clamped to [0, length()]), to within the quadrature tolerance
  /// (relative to the segment's length).
  double parameterAtArcLength(double s_m) const;
  /// The point at fraction u in [0, 1] of the arc length: c(t(u)) with s(t(u)) = u * length().
  Eigen::Vector2d positionAtFraction(double u) const;

 private:
  struct Segment {
    std::array<Eigen::Vector2d, 4> c;  ///< p(tau) = c0 + c1 tau + c2 tau^2 + c3 tau^3, tau in [0, 1]
    double length_m = 0.0;
  };
  Eigen::Vector2d segmentPosition(std::size_t i, double tau) const;
  Eigen::Vector2d segmentDerivative(std::size_t i, double tau) const;
  double segmentArcLength(std::size_t i, double tau0, double tau1) const;

  CatmullRomOptions options_;
  std::vector<Eigen::Vector2d> points_;
  std::vector<Segment> segments_;
  std::vector<double> cumulative_;  ///< arc length at the start of segment i; back() = total
  std::size_t dropped_ = 0;
};

}  // namespace tamar::eval
