// The paper's vehicle: a small catamaran as one Bullet rigid body. Buoyancy and drag come from
// sampling points along both hulls against the wave field, so roll, pitch and heave follow from
// the hull geometry, mass and inertia. Two stern thrusters (differential thrust) are driven by a
// line-of-sight route follower holding 5-7 knots.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "tamar/estimator/messages.hpp"
#include "tamar/sim/wave_field.hpp"

namespace tamar::sim {

/// Hull, mass and hydrodynamics. Body frame FLU with the origin at the centre of the design
/// waterplane (docs/conventions.md); the design draft follows from mass and waterplane area.
struct BoatOptions {
  double mass_kg = 150.0;
  double hull_length_m = 3.0;       ///< each hull
  double hull_beam_m = 0.30;        ///< each hull (waterplane width)
  double hull_separation_m = 1.5;   ///< centre to centre
  double hull_height_m = 0.45;      ///< keel to deck
  double com_height_m = 0.15;       ///< centre of mass above the design waterline
  double roll_gyration_m = 0.60;    ///< radii of gyration about the centre of mass
  double pitch_gyration_m = 0.85;
  double yaw_gyration_m = 0.90;
  int samples_per_hull = 6;         ///< buoyancy/drag sample columns along each hull
  double water_density_kgpm3 = 1010.0;  ///< brackish estuary water
  // Drag on the whole boat at design draft (spread over the submerged samples), relative to the water.
  double surge_drag_linear_nspm = 20.0;
  double surge_drag_quadratic_ns2pm2 = 12.0;
  double sway_drag_linear_nspm = 400.0;
  double sway_drag_quadratic_ns2pm2 = 300.0;
  double heave_damping_nspm = 1500.0;
  double max_thrust_n = 400.0;      ///< per thruster
  // Slowly varying yaw disturbance (wind gusts, current shear): Gauss-Markov torque.
  double yaw_disturbance_nm = 4.0;        ///< standard deviation
  double yaw_disturbance_tau_s = 3.0;     ///< correlation time
  void validate() const;  ///< throws std::invalid_argument naming the field
  double designDraftM() const;
};

/// Line-of-sight route following (Fossen's LOS guidance) with PD heading and PI speed control.
struct RouteOptions {
  std::vector<Eigen::Vector2d> waypoints_enu_m;  ///< at least 2, world ENU (x east, y north)
  double speed_kn = 6.0;             ///< held speed, 5-7 knots in the paper
  double lookahead_m = 12.0;         ///< LOS lookahead distance
  double heading_kp = 500.0;         ///< yaw torque per rad of heading error (N m / rad)
  double heading_kd = 400.0;         ///< yaw torque per rad/s of yaw rate (N m s / rad)
  double speed_kp = 150.0;           ///< thrust per m/s of speed error (N s / m)
  double speed_ki = 20.0;            ///< (N / m)
  /// Bounds of the world a route spans (the estuary is built along all of it, so memory and
  /// time grow with its length): waypoints within 50 km of the origin, at most 100 km long.
  static constexpr double kMaxWaypointDistanceM = 50'000.0;
  static constexpr double kMaxLengthM = 100'000.0;
  static constexpr std::size_t kMaxWaypoints = 10'000;
  void validate() const;
  double lengthM() const;
};

/// Truth at one instant. Velocities and accelerations refer to the body origin unless named.
struct BoatState {
  TimeNs t_ns = 0;
  Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_body_in_world_mps = Eigen::Vector3d::Zero();   ///< velocity of the body origin, world frame
  Eigen::Vector3d omega_body_radps = Eigen::Vector3d::Zero();      ///< angular velocity in the body frame
  Eigen::Vector3d alpha_body_radps2 = Eigen::Vector3d::Zero();     ///< angular acceleration in the body frame
  Eigen::Vector3d f_com_world_mps2 = Eigen::Vector3d::Zero();      ///< specific force at the centre of mass, world
  Eigen::Vector3d p_com_in_body_m = Eigen::Vector3d::Zero();
  double cross_track_m = 0.0;   ///< signed distance from the active route leg (left positive)
  int active_leg = 0;
  double thrust_n = 0.0;        ///< total thrust commanded

  /// Specific force (m/s^2) at a point fixed in the body, expressed in the body frame:
  /// f = f_com + alpha x r + omega x (omega x r), r from the centre of mass.
  Eigen::Vector3d specificForceAtBodyPoint(const Eigen::Vector3d& p_in_body_m) const;
  /// Roll, pitch, yaw (rad) of R_world_body = Rz(yaw) Ry(pitch) Rx(roll).
  Eigen::Vector3d rollPitchYaw() const;
};

/// Interpolates truth between two physics steps at time t (a <= t <= b).
BoatState interpolate(const BoatState& a, const BoatState& b, TimeNs t_ns);

/// The boat on Bullet. One step() advances physics by the fixed step.
class Boat {
 public:
  Boat(const BoatOptions& boat, const RouteOptions& route, const WaveField& waves, double step_s,
       std::uint64_t seed);
  ~Boat();
  Boat(const Boat&) = delete;
  Boat& operator=(const Boat&) = delete;

  /// Advances one physics step.
  void step();
  const BoatState& state() const { return state_; }
  double stepSeconds() const { return step_s_; }
  /// Hull sample points (body frame, at the keel) — for tests and drawing.
  const std::vector<Eigen::Vector3d>& hullSamplesInBody() const { return samples_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  BoatOptions boat_;
  RouteOptions route_;
  const WaveField& waves_;
  double step_s_;
  std::vector<Eigen::Vector3d> samples_;
  BoatState state_;
};

}  // namespace tamar::sim
