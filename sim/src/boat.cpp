#include "tamar/sim/boat.hpp"

#include <btBulletDynamicsCommon.h>
#include <BulletCollision/CollisionShapes/btEmptyShape.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

namespace tamar::sim {
namespace {

constexpr double kG = 9.80665;

btVector3 toBt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
Eigen::Vector3d fromBt(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

double wrapPi(double a) {
  a = std::fmod(a + std::numbers::pi, 2.0 * std::numbers::pi);
  if (a < 0) a += 2.0 * std::numbers::pi;
  return a - std::numbers::pi;
}

void require(bool ok, const char* field, const char* why) {
  if (!ok) throw std::invalid_argument(std::string(field) + ": " + why);
}

}  // namespace

void BoatOptions::validate() const {
  require(mass_kg > 1.0 && mass_kg < 10000.0, "BoatOptions.mass_kg", "must be in (1, 10000)");
  require(hull_length_m > 0.3 && hull_length_m < 30.0, "BoatOptions.hull_length_m", "must be in (0.3, 30)");
  require(hull_beam_m > 0.05 && hull_beam_m < 5.0, "BoatOptions.hull_beam_m", "must be in (0.05, 5)");
  require(hull_separation_m > hull_beam_m && hull_separation_m < 20.0, "BoatOptions.hull_separation_m",
          "must exceed hull_beam_m and be < 20");
  require(hull_height_m > designDraftM() * 1.2 && hull_height_m < 5.0, "BoatOptions.hull_height_m",
          "must exceed 1.2 x the design draft (mass / (density x waterplane area)) and be < 5");
  require(std::fabs(com_height_m) < hull_height_m, "BoatOptions.com_height_m", "must be within +-hull_height_m");
  require(roll_gyration_m > 0 && pitch_gyration_m > 0 && yaw_gyration_m > 0, "BoatOptions.*_gyration_m",
          "must be > 0");
  require(samples_per_hull >= 2 && samples_per_hull <= 64, "BoatOptions.samples_per_hull", "must be in [2, 64]");
  require(water_density_kgpm3 > 900 && water_density_kgpm3 < 1100, "BoatOptions.water_density_kgpm3",
          "must be in (900, 1100)");
  require(surge_drag_linear_nspm >= 0 && surge_drag_quadratic_ns2pm2 >= 0 && sway_drag_linear_nspm >= 0 &&
              sway_drag_quadratic_ns2pm2 >= 0 && heave_damping_nspm >= 0,
          "BoatOptions.*_drag_*", "must be >= 0");
  require(surge_drag_linear_nspm + surge_drag_quadratic_ns2pm2 > 0, "BoatOptions.surge_drag_*",
          "at least one must be > 0");
  require(max_thrust_n > 0 && max_thrust_n < 1e5, "BoatOptions.max_thrust_n", "must be in (0, 1e5)");
  require(yaw_disturbance_nm >= 0 && yaw_disturbance_nm < 1e4, "BoatOptions.yaw_disturbance_nm", "must be in [0, 1e4)");
  require(yaw_disturbance_tau_s > 0.01 && yaw_disturbance_tau_s < 1000, "BoatOptions.yaw_disturbance_tau_s",
          "must be in (0.01, 1000)");
  require(windage_area_m2 >= 0 && windage_area_m2 < 1000, "BoatOptions.windage_area_m2", "must be in [0, 1000)");
  require(wind_drag_coefficient >= 0 && wind_drag_coefficient <= 3, "BoatOptions.wind_drag_coefficient",
          "must be in [0, 3]");
  require(std::fabs(windage_centre_x_m) <= hull_length_m / 2, "BoatOptions.windage_centre_x_m",
          "must be within +-hull_length_m / 2");
  require(windage_height_m >= 0 && windage_height_m < 10, "BoatOptions.windage_height_m", "must be in [0, 10)");
}

double BoatOptions::designDraftM() const {
  return mass_kg / (water_density_kgpm3 * 2.0 * hull_length_m * hull_beam_m);
}

void RouteOptions::validate() const {
  require(waypoints_enu_m.size() >= 2 && waypoints_enu_m.size() <= kMaxWaypoints, "RouteOptions.waypoints_enu_m",
          "needs 2 to 10000 waypoints");
  // The world is built along the whole route: bound it (finite, near the origin, not too long).
  for (const auto& p : waypoints_enu_m)
    require(p.allFinite() && p.cwiseAbs().maxCoeff() <= kMaxWaypointDistanceM, "RouteOptions.waypoints_enu_m",
            "every waypoint must be finite and within 50 km of the origin (east and north)");
  require(lengthM() <= kMaxLengthM, "RouteOptions.waypoints_enu_m", "the route must be at most 100 km long");
  for (std::size_t i = 1; i < waypoints_enu_m.size(); ++i)
    require((waypoints_enu_m[i] - waypoints_enu_m[i - 1]).norm() > 1.0, "RouteOptions.waypoints_enu_m",
            "consecutive waypoints must be more than 1 m apart");
  require(speed_kn >= 0.5 && speed_kn <= 20.0, "RouteOptions.speed_kn", "must be in [0.5, 20]");
  require(lookahead_m >= 1.0 && lookahead_m <= 200.0, "RouteOptions.lookahead_m", "must be in [1, 200]");
  require(heading_kp >= 0 && heading_kd >= 0 && speed_kp >= 0 && speed_ki >= 0, "RouteOptions.*_k?",
          "gains must be >= 0");
  require(speeds_kn.empty() || speeds_kn.size() == waypoints_enu_m.size(), "RouteOptions.speeds_kn",
          "must have one speed per waypoint (or be absent)");
  for (double v : speeds_kn)
    require(v >= 0.5 && v <= 20.0, "RouteOptions.speeds_kn", "every speed must be in [0.5, 20]");
  require(start_hold_s >= 0 && start_hold_s <= 600, "RouteOptions.start_hold_s", "must be in [0, 600]");
}

double RouteOptions::speedAtMps(double s_m) const {
  if (speeds_kn.empty()) return speed_kn * 1852.0 / 3600.0;  // (the same rounding as before speeds_kn)
  double cum = 0.0;
  for (std::size_t i = 1; i < waypoints_enu_m.size(); ++i) {
    const double len = (waypoints_enu_m[i] - waypoints_enu_m[i - 1]).norm();
    if (s_m <= cum + len || i + 1 == waypoints_enu_m.size()) {
      const double f = std::clamp((s_m - cum) / len, 0.0, 1.0);
      return ((1 - f) * speeds_kn[i - 1] + f * speeds_kn[i]) * 1852.0 / 3600.0;
    }
    cum += len;
  }
  return speeds_kn.back() * 1852.0 / 3600.0;
}

double RouteOptions::lengthM() const {
  double l = 0;
  for (std::size_t i = 1; i < waypoints_enu_m.size(); ++i) l += (waypoints_enu_m[i] - waypoints_enu_m[i - 1]).norm();
  return l;
}

Eigen::Vector3d BoatState::specificForceAtBodyPoint(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d r = p - p_com_in_body_m;
  const Eigen::Vector3d f_com_body = T_world_body.linear().transpose() * f_com_world_mps2;
  return f_com_body + alpha_body_radps2.cross(r) + omega_body_radps.cross(omega_body_radps.cross(r));
}

Eigen::Vector3d BoatState::rollPitchYaw() const {
  const Eigen::Matrix3d R = T_world_body.linear();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Eigen::Vector3d(roll, pitch, yaw);
}

BoatState interpolate(const BoatState& a, const BoatState& b, TimeNs t_ns) {
  if (t_ns <= a.t_ns || b.t_ns <= a.t_ns) return a.t_ns >= t_ns ? a : b;
  if (t_ns >= b.t_ns) return b;
  const double s = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  BoatState o = b;  // the forces of interval [a, b] are piecewise constant: keep b's
  o.t_ns = t_ns;
  const Eigen::Quaterniond qa(a.T_world_body.linear()), qb(b.T_world_body.linear());
  o.T_world_body.linear() = qa.slerp(s, qb).toRotationMatrix();
  o.T_world_body.translation() = (1 - s) * a.T_world_body.translation() + s * b.T_world_body.translation();
  o.v_body_in_world_mps = (1 - s) * a.v_body_in_world_mps + s * b.v_body_in_world_mps;
  o.omega_body_radps = (1 - s) * a.omega_body_radps + s * b.omega_body_radps;
  return o;
}

struct Boat::Impl {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  btEmptyShape shape;
  std::unique_ptr<btRigidBody> body;
  std::mt19937_64 rng;
  std::normal_distribution<double> normal{0.0, 1.0};
  double yaw_disturbance_nm = 0.0;
  double speed_integral = 0.0;
  int leg = 0;
  TimeNs t_ns = 0;
  TimeNs step_ns = 0;
  ~Impl() {
    if (body) world.removeRigidBody(body.get());
  }
};

Boat::Boat(const BoatOptions& boat, const RouteOptions& route, const WaveField& waves, double step_s,
           std::uint64_t seed, const TidalStream* current, const Wind* wind)
    : impl_(std::make_unique<Impl>()), boat_(boat), route_(route), waves_(waves), current_(current), wind_(wind),
      step_s_(step_s) {
  boat_.validate();
  route_.validate();
  require(step_s >= 1e-4 && step_s <= 0.01, "physics_step_s", "must be in [0.0001, 0.01]");
  impl_->rng.seed(seed);
  impl_->step_ns = secondsToNs(step_s);
  const double draft = boat_.designDraftM();
  const double b = boat_.hull_separation_m / 2.0;
  for (double side : {+1.0, -1.0})
    for (int i = 0; i < boat_.samples_per_hull; ++i) {
      const double x = boat_.hull_length_m * ((i + 0.5) / boat_.samples_per_hull - 0.5);
      samples_.emplace_back(x, side * b, -draft);
    }

  const double m = boat_.mass_kg;
  const btVector3 inertia(m * boat_.roll_gyration_m * boat_.roll_gyration_m,
                          m * boat_.pitch_gyration_m * boat_.pitch_gyration_m,
                          m * boat_.yaw_gyration_m * boat_.yaw_gyration_m);
  btRigidBody::btRigidBodyConstructionInfo info(m, nullptr, &impl_->shape, inertia);
  info.m_linearDamping = 0;
  info.m_angularDamping = 0;
  impl_->body = std::make_unique<btRigidBody>(info);
  impl_->body->setActivationState(DISABLE_DEACTIVATION);
  impl_->world.setGravity(btVector3(0, 0, -kG));
  impl_->world.addRigidBody(impl_->body.get(), 0, 0);  // no collisions: forces only

  // Start on the first waypoint, heading along the first leg, at the route speed, level, at design draft.
  const Eigen::Vector2d d = route_.waypoints_enu_m[1] - route_.waypoints_enu_m[0];
  const double yaw = std::atan2(d.y(), d.x());
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d p_com_body(0, 0, boat_.com_height_m);
  const Eigen::Vector3d p_body(route_.waypoints_enu_m[0].x(), route_.waypoints_enu_m[0].y(), 0.0);
  const Eigen::Vector3d p_com = p_body + R * p_com_body;
  const Eigen::Quaterniond q(R);
  btTransform tr;
  tr.setOrigin(toBt(p_com));
  tr.setRotation(btQuaternion(q.x(), q.y(), q.z(), q.w()));
  impl_->body->setWorldTransform(tr);
  // Under way at the first waypoint's speed through the water, or at rest at the quay.
  const Eigen::Vector3d c0 = current_ ? Eigen::Vector3d(current_->velocityAt(p_body.x(), p_body.y(), 0.0).x(),
                                                        current_->velocityAt(p_body.x(), p_body.y(), 0.0).y(), 0.0)
                                      : Eigen::Vector3d::Zero();
  const bool hold = route_.start_hold_s > 0.0;
  const double u = hold ? 0.0 : route_.speedAtMps(0.0);
  const Eigen::Vector3d v0 = hold ? Eigen::Vector3d::Zero() : Eigen::Vector3d(R * Eigen::Vector3d(u, 0, 0) + c0);
  impl_->body->setLinearVelocity(toBt(v0));
  impl_->body->setAngularVelocity(btVector3(0, 0, 0));

  state_.t_ns = 0;
  state_.T_world_body.linear() = R;
  state_.T_world_body.translation() = p_body;
  state_.v_body_in_world_mps = v0;
  state_.p_com_in_body_m = p_com_body;
  state_.f_com_world_mps2 = Eigen::Vector3d(0, 0, kG);
  state_.held = hold;
  fillWorld(state_, 0.0);
}

void Boat::fillWorld(BoatState& s, double t_s) const {
  const Eigen::Vector3d p = s.T_world_body.translation();
  s.current_in_world_mps.setZero();
  if (current_) s.current_in_world_mps.head<2>() = current_->velocityAt(p.x(), p.y(), t_s);
  s.wind_in_world_mps.setZero();
  if (wind_) s.wind_in_world_mps.head<2>() = wind_->velocityAt(t_s);
  s.v_water_in_world_mps = s.v_body_in_world_mps - s.current_in_world_mps;
  s.v_water_in_world_mps.z() = 0.0;
  const Eigen::Vector2d v = s.v_body_in_world_mps.head<2>();
  const Eigen::Matrix3d& R = s.T_world_body.linear();
  s.crab_rad = v.norm() < 0.3 ? 0.0 : wrapPi(std::atan2(v.y(), v.x()) - std::atan2(R(1, 0), R(0, 0)));
}

Eigen::Vector3d Boat::windForceWorld(const Eigen::Matrix3d& R, const Eigen::Vector3d& v_com, double t_s) const {
  // Calm air (no wind keys): no air drag at all, so still-water scenarios keep their numbers.
  if (!wind_ || boat_.windage_area_m2 == 0.0 || (wind_->options().speed_mps == 0.0 && wind_->options().gust_std_mps == 0.0))
    return Eigen::Vector3d::Zero();
  constexpr double kAirDensity = 1.225;
  const Eigen::Vector2d w = wind_->velocityAt(t_s);
  Eigen::Vector3d v_a_body = R.transpose() * (Eigen::Vector3d(w.x(), w.y(), 0.0) - v_com);
  v_a_body.z() = 0.0;
  const double frontal = boat_.windage_area_m2 * (boat_.hull_separation_m + boat_.hull_beam_m) / boat_.hull_length_m;
  const double q = 0.5 * kAirDensity * boat_.wind_drag_coefficient * v_a_body.norm();
  return R * Eigen::Vector3d(q * frontal * v_a_body.x(), q * boat_.windage_area_m2 * v_a_body.y(), 0.0);
}

double Boat::routeProgressM(const Eigen::Vector2d& pos) const {
  const auto& wp = route_.waypoints_enu_m;
  double cum = 0.0;
  for (int i = 0; i < impl_->leg; ++i) cum += (wp[i + 1] - wp[i]).norm();
  const Eigen::Vector2d a = wp[impl_->leg], b = wp[impl_->leg + 1];
  return cum + std::max(0.0, (pos - a).dot((b - a).normalized()));
}

Boat::~Boat() = default;

/// The body at the start of a step (before Bullet advances it).
struct Boat::Kinematics {
  Eigen::Matrix3d R;          ///< R_world_body
  Eigen::Vector3d p_com;      ///< centre of mass, world
  Eigen::Vector3d v_com;      ///< its velocity, world
  Eigen::Vector3d w_world;    ///< angular velocity, world
  Eigen::Vector3d p_com_body; ///< centre of mass in the body frame
  Eigen::Vector2d pos;        ///< the body origin's horizontal position (guidance)
  double t_s = 0.0;
};

void Boat::step() {
  btRigidBody& body = *impl_->body;
  if (nsToSeconds(impl_->t_ns) < route_.start_hold_s) {
    // Moored at the quay: held still (the crew powers up; the IMU sees gravity only).
    impl_->t_ns += impl_->step_ns;
    state_.t_ns = impl_->t_ns;
    state_.held = nsToSeconds(impl_->t_ns) < route_.start_hold_s;
    fillWorld(state_, nsToSeconds(impl_->t_ns));
    return;
  }
  state_.held = false;
  const Kinematics k = kinematics();
  Eigen::Vector3d f_total = Eigen::Vector3d::Zero();
  body.clearForces();
  applyHullForces(k, f_total);
  double cross_track_m = 0.0;
  const double tau = steeringTorque(k, &cross_track_m);
  applyWindForce(k, f_total);
  double u_d = 0.0;
  const double thrust_n = applyThrust(k, tau, f_total, &u_d);
  body.applyTorque(btVector3(0, 0, impl_->yaw_disturbance_nm));

  impl_->world.stepSimulation(static_cast<btScalar>(step_s_), 0, static_cast<btScalar>(step_s_));
  impl_->t_ns += impl_->step_ns;
  recordTruth(k, f_total, cross_track_m, thrust_n, u_d);
}

Boat::Kinematics Boat::kinematics() const {
  const btRigidBody& body = *impl_->body;
  const btTransform& tr = body.getWorldTransform();
  const btQuaternion bq = tr.getRotation();
  Kinematics k;
  k.p_com = fromBt(tr.getOrigin());
  k.R = Eigen::Quaterniond(bq.w(), bq.x(), bq.y(), bq.z()).toRotationMatrix();
  k.v_com = fromBt(body.getLinearVelocity());
  k.w_world = fromBt(body.getAngularVelocity());
  k.p_com_body = Eigen::Vector3d(0, 0, boat_.com_height_m);
  k.t_s = nsToSeconds(impl_->t_ns);
  const Eigen::Vector3d p_body = k.p_com - k.R * k.p_com_body;
  k.pos = p_body.head<2>();
  return k;
}

/// Hull columns: buoyancy rho g A d (vertical) and drag relative to the water particle velocity.
void Boat::applyHullForces(const Kinematics& k, Eigen::Vector3d& f_total) {
  btRigidBody& body = *impl_->body;
  const double draft = boat_.designDraftM();
  const double column_area = boat_.hull_length_m * boat_.hull_beam_m / boat_.samples_per_hull;
  const double n_samples = static_cast<double>(samples_.size());
  const Eigen::Vector3d c_lin(boat_.surge_drag_linear_nspm, boat_.sway_drag_linear_nspm, boat_.heave_damping_nspm);
  const Eigen::Vector3d c_quad(boat_.surge_drag_quadratic_ns2pm2, boat_.sway_drag_quadratic_ns2pm2, 0.0);
  for (const Eigen::Vector3d& s : samples_) {
    const Eigen::Vector3d r = k.R * (s - k.p_com_body);
    const Eigen::Vector3d P = k.p_com + r;
    const WaveSample w = waves_.sampleAtWorldPoint(P.x(), P.y(), k.t_s);
    const double d = std::clamp(w.height_m - P.z(), 0.0, boat_.hull_height_m);
    if (d <= 0.0) continue;
    Eigen::Vector3d f(0, 0, boat_.water_density_kgpm3 * kG * column_area * d);
    Eigen::Vector3d v_water = w.velocity_mps;  // wave orbital velocity plus the tidal stream
    if (current_) v_water.head<2>() += current_->velocityAt(P.x(), P.y(), k.t_s);
    const Eigen::Vector3d v_rel_body = k.R.transpose() * (k.v_com + k.w_world.cross(r) - v_water);
    const double weight = d / (draft * n_samples);
    const Eigen::Vector3d drag_body =
        -weight * (c_lin.cwiseProduct(v_rel_body) + c_quad.cwiseProduct(v_rel_body.cwiseAbs().cwiseProduct(v_rel_body)));
    f += k.R * drag_body;
    body.applyForce(toBt(f), toBt(r));
    f_total += f;
  }
}

/// Line-of-sight guidance on the active leg (advanced when passed): the yaw torque the two
/// thrusters are to give. Also steps the yaw disturbance (one normal draw).
double Boat::steeringTorque(const Kinematics& k, double* cross_track_m) {
  const auto& wp = route_.waypoints_enu_m;
  const Eigen::Vector2d& pos = k.pos;
  while (impl_->leg + 2 < static_cast<int>(wp.size())) {
    const Eigen::Vector2d a = wp[impl_->leg], b = wp[impl_->leg + 1];
    const double along = (pos - a).dot((b - a).normalized());
    if (along < (b - a).norm()) break;
    ++impl_->leg;
  }
  const Eigen::Vector2d a = wp[impl_->leg], b = wp[impl_->leg + 1];
  const double alpha = std::atan2(b.y() - a.y(), b.x() - a.x());
  const double e = -(pos.x() - a.x()) * std::sin(alpha) + (pos.y() - a.y()) * std::cos(alpha);
  const double psi_d = alpha - std::atan(e / route_.lookahead_m);
  const double psi = std::atan2(k.R(1, 0), k.R(0, 0));
  const double yaw_rate = (k.R.transpose() * k.w_world).z();
  const double phi = std::exp(-step_s_ / boat_.yaw_disturbance_tau_s);
  impl_->yaw_disturbance_nm = phi * impl_->yaw_disturbance_nm +
                              boat_.yaw_disturbance_nm * std::sqrt(1 - phi * phi) * impl_->normal(impl_->rng);
  *cross_track_m = e;
  return route_.heading_kp * wrapPi(psi_d - psi) - route_.heading_kd * yaw_rate;
}

/// Wind drag at the centre of effort: leeway, heel and a yaw moment.
void Boat::applyWindForce(const Kinematics& k, Eigen::Vector3d& f_total) {
  if (const Eigen::Vector3d fw = windForceWorld(k.R, k.v_com, k.t_s); fw.squaredNorm() > 0.0) {
    const Eigen::Vector3d r = k.R * (Eigen::Vector3d(boat_.windage_centre_x_m, 0.0, boat_.windage_height_m) - k.p_com_body);
    impl_->body->applyForce(toBt(fw), toBt(r));
    f_total += fw;
  }
}

/// Speed through the water: feed-forward drag at the set speed plus PI on the surge speed, split
/// between the two thrusters with the steering torque `tau`. Returns the total thrust; `u_d` is
/// the commanded speed.
double Boat::applyThrust(const Kinematics& k, double tau, Eigen::Vector3d& f_total, double* u_d_out) {
  const double u_d = route_.speedAtMps(routeProgressM(k.pos));
  Eigen::Vector3d v_water_com = k.v_com;
  if (current_) v_water_com.head<2>() -= current_->velocityAt(k.p_com.x(), k.p_com.y(), k.t_s);
  const double u = (k.R.transpose() * v_water_com).x();
  impl_->speed_integral = std::clamp(impl_->speed_integral + (u_d - u) * step_s_, -20.0, 20.0);
  const double thrust = boat_.surge_drag_linear_nspm * u_d + boat_.surge_drag_quadratic_ns2pm2 * u_d * u_d +
                        route_.speed_kp * (u_d - u) + route_.speed_ki * impl_->speed_integral;
  const double half = boat_.hull_separation_m / 2.0;
  const double t_right = std::clamp(thrust / 2 + tau / (4 * half), -0.25 * boat_.max_thrust_n, boat_.max_thrust_n);
  const double t_left = std::clamp(thrust / 2 - tau / (4 * half), -0.25 * boat_.max_thrust_n, boat_.max_thrust_n);
  for (const auto& [side, t] : {std::pair{-1.0, t_right}, std::pair{+1.0, t_left}}) {
    const Eigen::Vector3d r = k.R * (Eigen::Vector3d(-boat_.hull_length_m / 2, side * half, 0.0) - k.p_com_body);
    const Eigen::Vector3d f = k.R * Eigen::Vector3d(t, 0, 0);
    impl_->body->applyForce(toBt(f), toBt(r));
    f_total += f;
  }
  *u_d_out = u_d;
  return t_left + t_right;
}

/// The new truth after Bullet's step (`before`: the body at the step's start).
void Boat::recordTruth(const Kinematics& before, const Eigen::Vector3d& f_total, double cross_track_m, double thrust_n,
                       double u_d) {
  const btRigidBody& body = *impl_->body;
  const btTransform& tr2 = body.getWorldTransform();
  const btQuaternion q2 = tr2.getRotation();
  const Eigen::Matrix3d R2 = Eigen::Quaterniond(q2.w(), q2.x(), q2.y(), q2.z()).normalized().toRotationMatrix();
  const Eigen::Vector3d p_com2 = fromBt(tr2.getOrigin());
  const Eigen::Vector3d w2 = fromBt(body.getAngularVelocity());
  const Eigen::Vector3d v2 = fromBt(body.getLinearVelocity());
  const Eigen::Vector3d r_origin = -R2 * before.p_com_body;
  state_.t_ns = impl_->t_ns;
  state_.T_world_body.linear() = R2;
  state_.T_world_body.translation() = p_com2 + r_origin;
  state_.v_body_in_world_mps = v2 + w2.cross(r_origin);
  state_.alpha_body_radps2 = R2.transpose() * (w2 - before.w_world) / step_s_;
  state_.omega_body_radps = R2.transpose() * w2;
  state_.f_com_world_mps2 = f_total / boat_.mass_kg;
  state_.p_com_in_body_m = before.p_com_body;
  state_.cross_track_m = cross_track_m;
  state_.active_leg = impl_->leg;
  state_.thrust_n = thrust_n;
  state_.commanded_speed_mps = u_d;
  fillWorld(state_, nsToSeconds(impl_->t_ns));
}

}  // namespace tamar::sim
