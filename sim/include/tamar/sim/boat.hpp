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
#include "tamar/sim/world.hpp"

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
  // Wind drag on the above-water area (docs/scenarios.md): F = 1/2 rho_air C A |v_a| v_a, with the
  // apparent wind v_a = wind - boat, per body axis: the lateral area below, the frontal area
  // that times (hull_separation_m + hull_beam_m) / hull_length_m. Applied at the centre of
  // effort: leeway, heel and a yaw moment.
  double windage_area_m2 = 1.5;           ///< lateral above-water area (hulls, deck, mast, electronics)
  double wind_drag_coefficient = 1.0;     ///< C (bluff bodies: 0.8-1.2)
  double windage_centre_x_m = 0.25;       ///< centre of effort ahead of the body origin (m)
  double windage_height_m = 0.5;          ///< centre of effort above the design waterline (m)
  void validate() const;  ///< throws std::invalid_argument naming the field
  double designDraftM() const;
};

/// Line-of-sight route following (Fossen's LOS guidance) with PD heading and PI speed control.
struct RouteOptions {
  std::vector<Eigen::Vector2d> waypoints_enu_m;  ///< at least 2, world ENU (x east, y north)
  double speed_kn = 6.0;             ///< held speed through the water, 5-7 knots in the paper
  /// Beyond one speed: the commanded speed through the water at each waypoint (knots, same length
  /// as the waypoints), interpolated along the route; empty = speed_kn everywhere.
  std::vector<double> speeds_kn;
  /// The boat lies still at the quay (held: moored) for this long before setting off from rest;
  /// 0 = it starts under way at the first waypoint's speed.
  double start_hold_s = 0.0;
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
  /// The commanded speed through the water (m/s) at arc length s along the route.
  double speedAtMps(double s_m) const;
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
  // The world at the boat (body origin), world ENU, horizontal (z = 0).
  Eigen::Vector3d current_in_world_mps = Eigen::Vector3d::Zero();     ///< tidal stream
  Eigen::Vector3d v_water_in_world_mps = Eigen::Vector3d::Zero();     ///< velocity through the water
  Eigen::Vector3d wind_in_world_mps = Eigen::Vector3d::Zero();        ///< true wind (where it blows to)
  double crab_rad = 0.0;        ///< course over ground minus heading (0 below 0.3 m/s over ground)
  double commanded_speed_mps = 0.0;  ///< through the water (0 while held at the quay)
  bool held = false;            ///< lying still at the quay (route.start_hold_s)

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
  /// `current` and `wind` (optional, not owned, must outlive the boat): still water, calm air when null.
  Boat(const BoatOptions& boat, const RouteOptions& route, const WaveField& waves, double step_s,
       std::uint64_t seed, const TidalStream* current = nullptr, const Wind* wind = nullptr);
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
  const TidalStream* current_;
  const Wind* wind_;
  double step_s_;
  std::vector<Eigen::Vector3d> samples_;
  BoatState state_;
  void fillWorld(BoatState& s, double t_s) const;
  Eigen::Vector3d windForceWorld(const Eigen::Matrix3d& R, const Eigen::Vector3d& v_com, double t_s) const;
  double routeProgressM(const Eigen::Vector2d& pos) const;
  // step()'s stages, in order.
  struct Kinematics;
  Kinematics kinematics() const;
  void applyHullForces(const Kinematics& k, Eigen::Vector3d& f_total);
  double steeringTorque(const Kinematics& k, double* cross_track_m);
  void applyWindForce(const Kinematics& k, Eigen::Vector3d& f_total);
  double applyThrust(const Kinematics& k, double tau, Eigen::Vector3d& f_total, double* u_d);
  void recordTruth(const Kinematics& before, const Eigen::Vector3d& f_total, double cross_track_m, double thrust_n,
                   double u_d);
};

}  // namespace tamar::sim
