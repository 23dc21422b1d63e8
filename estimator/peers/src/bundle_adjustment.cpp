#include "tamar/peers/bundle_adjustment.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

namespace tamar::peers {
namespace {

// r = f (pi(R_map_cam^T d) - m): the pixel residual of a ray d (map axes) seen by the camera.
template <typename T>
void projectionResidual(const T* aa_map_cam, const T* d, const Eigen::Vector2d& m, double focal, T* r) {
  const T aa_cam_map[3] = {-aa_map_cam[0], -aa_map_cam[1], -aa_map_cam[2]};
  T x[3];
  ceres::AngleAxisRotatePoint(aa_cam_map, d, x);
  r[0] = T(focal) * (x[0] / x[2] - T(m.x()));
  r[1] = T(focal) * (x[1] / x[2] - T(m.y()));
}

struct ReprojectionResidual {
  Eigen::Vector2d m;
  double focal;

  template <typename T>
  bool operator()(const T* aa_map_cam, const T* p_cam_in_map, const T* X, T* r) const {
    const T d[3] = {X[0] - p_cam_in_map[0], X[1] - p_cam_in_map[1], X[2] - p_cam_in_map[2]};
    projectionResidual(aa_map_cam, d, m, focal, r);
    return true;
  }
};

struct HostedReprojectionResidual {
  Eigen::Vector3d u_host;  // unit bearing in the host camera
  Eigen::Vector2d m;
  double focal;

  template <typename T>
  bool operator()(const T* aa_host, const T* p_host, const T* aa_map_cam, const T* p_cam_in_map, const T* rho, T* r) const {
    const T u[3] = {T(u_host.x()), T(u_host.y()), T(u_host.z())};
    T ray[3];
    ceres::AngleAxisRotatePoint(aa_host, u, ray);  // R_h u
    const T d[3] = {ray[0] + rho[0] * (p_host[0] - p_cam_in_map[0]), ray[1] + rho[0] * (p_host[1] - p_cam_in_map[1]),
                    ray[2] + rho[0] * (p_host[2] - p_cam_in_map[2])};
    projectionResidual(aa_map_cam, d, m, focal, r);
    return true;
  }
};

struct AccelerationResidual {
  double w_ab, w_bc, w;  // 1/(t_b - t_a), 1/(t_c - t_b), 1/(sigma (t_c - t_a)/2)
  template <typename T>
  bool operator()(const T* pa, const T* pb, const T* pc, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = T(w) * ((pc[i] - pb[i]) * T(w_bc) - (pb[i] - pa[i]) * T(w_ab));
    return true;
  }
};

/// The azimuth (rad) of a camera's optical axis in the map's level plane (x-y).
double opticalAxisAzimuth(const Eigen::Matrix3d& R_map_cam) { return std::atan2(R_map_cam(1, 2), R_map_cam(0, 2)); }

struct CrabRateResidual {
  double cb, sb, cc, sc;  // cos and sin of the headings of b and c
  double w;               // 1/(sigma sqrt(dt))
  template <typename T>
  bool operator()(const T* pa, const T* pb, const T* pc, T* r) const {
    const T dx1 = pb[0] - pa[0], dy1 = pb[1] - pa[1], dx2 = pc[0] - pb[0], dy2 = pc[1] - pb[1];
    const T ux = T(cb) * dx1 + T(sb) * dy1, uy = -T(sb) * dx1 + T(cb) * dy1;  // turned by -heading_b
    const T vx = T(cc) * dx2 + T(sc) * dy2, vy = -T(sc) * dx2 + T(cc) * dy2;
    using std::atan2;
    r[0] = T(w) * atan2(ux * vy - uy * vx, ux * vx + uy * vy);
    return true;
  }
};

struct GyroResidual {
  Eigen::Quaterniond q_gyro;  // dR_gyro_a_b
  double dt, w;               // 1/(sigma sqrt(dt))
  template <typename T>
  bool operator()(const T* aa_a, const T* aa_b, const T* b, T* r) const {
    T qa[4], qb[4], qa_inv[4], q_ab[4], q_corr[4], q_pred[4], q_pred_inv[4], q_err[4];
    ceres::AngleAxisToQuaternion(aa_a, qa);
    ceres::AngleAxisToQuaternion(aa_b, qb);
    qa_inv[0] = qa[0], qa_inv[1] = -qa[1], qa_inv[2] = -qa[2], qa_inv[3] = -qa[3];
    ceres::QuaternionProduct(qa_inv, qb, q_ab);  // R_a^T R_b
    const T minus_b_dt[3] = {-b[0] * T(dt), -b[1] * T(dt), -b[2] * T(dt)};
    ceres::AngleAxisToQuaternion(minus_b_dt, q_corr);
    const T qg[4] = {T(q_gyro.w()), T(q_gyro.x()), T(q_gyro.y()), T(q_gyro.z())};
    ceres::QuaternionProduct(qg, q_corr, q_pred);  // the gyro's, bias removed
    q_pred_inv[0] = q_pred[0], q_pred_inv[1] = -q_pred[1], q_pred_inv[2] = -q_pred[2], q_pred_inv[3] = -q_pred[3];
    ceres::QuaternionProduct(q_pred_inv, q_ab, q_err);
    // Small-angle log (the error is a few mrad): 2 vec(q), sign-fixed to the short way round.
    const T s = q_err[0] < T(0) ? T(-2) : T(2);
    for (int i = 0; i < 3; ++i) r[i] = T(w) * s * q_err[i + 1];
    return true;
  }
};

struct VectorPriorResidual {  // w (v - v0): a position prior, and the gyro bias's
  Eigen::Vector3d p0;
  double w;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = T(w) * (p[i] - T(p0[i]));
    return true;
  }
};

Eigen::Vector3d angleAxisOf(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d rotationOf(const Eigen::Vector3d& aa) {
  const double a = aa.norm();
  return a < 1e-15 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(a, aa / a).toRotationMatrix();
}

double rmsPx(const std::vector<BaCamera>& cams, const std::vector<Eigen::Vector3d>& pts,
             const std::vector<BaObservation>& obs, double focal) {
  if (obs.empty()) return 0.0;
  double s = 0.0;
  for (const auto& o : obs) {
    const double e = reprojectionErrorPx(cams[static_cast<std::size_t>(o.camera)].pose,
                                         pts[static_cast<std::size_t>(o.point)], o.m, focal);
    s += std::isfinite(e) ? e * e : 1e6;
  }
  return std::sqrt(s / static_cast<double>(obs.size()));
}

}  // namespace

void BundleAdjustmentOptions::validate() const {
  if (max_iterations < 1) throw std::invalid_argument("bundle_adjustment.max_iterations must be >= 1");
  if (!(huber_px > 0.0)) throw std::invalid_argument("bundle_adjustment.huber_px must be > 0");
  if (!(focal_px > 0.0)) throw std::invalid_argument("bundle_adjustment.focal_px must be > 0");
  if (fixed_keyframes < 1) throw std::invalid_argument("bundle_adjustment.fixed_keyframes must be >= 1");
  if (!(accel_sigma_mps2 >= 0.0) || !std::isfinite(accel_sigma_mps2))
    throw std::invalid_argument("bundle_adjustment.accel_sigma_mps2 must be >= 0 (0: off)");
  if (!(crab_rate_sigma_rad_per_sqrt_s >= 0.0) || !std::isfinite(crab_rate_sigma_rad_per_sqrt_s))
    throw std::invalid_argument("bundle_adjustment.crab_rate_sigma_rad_per_sqrt_s must be >= 0 (0: off)");
  if (!(gyro_noise_rad_per_sqrt_s >= 0.0) || !std::isfinite(gyro_noise_rad_per_sqrt_s))
    throw std::invalid_argument("bundle_adjustment.gyro_noise_rad_per_sqrt_s must be >= 0 (0: off)");
  if (!(gyro_bias_sigma_radps > 0.0) || !std::isfinite(gyro_bias_sigma_radps))
    throw std::invalid_argument("bundle_adjustment.gyro_bias_sigma_radps must be > 0");
}

std::unique_ptr<ceres::CostFunction> makeAccelerationCost(double t_a, double t_b, double t_c, double sigma_mps2) {
  if (!(t_a < t_b && t_b < t_c) || !(sigma_mps2 > 0.0))
    throw std::invalid_argument("makeAccelerationCost: needs t_a < t_b < t_c and sigma > 0");
  return std::make_unique<ceres::AutoDiffCostFunction<AccelerationResidual, 3, 3, 3, 3>>(
      new AccelerationResidual{1.0 / (t_b - t_a), 1.0 / (t_c - t_b), 2.0 / (sigma_mps2 * (t_c - t_a))});
}

std::unique_ptr<ceres::CostFunction> makeCrabRateCost(double t_a, double t_b, double t_c, double heading_b_rad,
                                                      double heading_c_rad, double sigma_rad_per_sqrt_s) {
  if (!(t_a < t_b && t_b < t_c) || !(sigma_rad_per_sqrt_s > 0.0))
    throw std::invalid_argument("makeCrabRateCost: needs t_a < t_b < t_c and sigma > 0");
  return std::make_unique<ceres::AutoDiffCostFunction<CrabRateResidual, 1, 3, 3, 3>>(new CrabRateResidual{
      std::cos(heading_b_rad), std::sin(heading_b_rad), std::cos(heading_c_rad), std::sin(heading_c_rad),
      1.0 / (sigma_rad_per_sqrt_s * std::sqrt(0.5 * (t_c - t_a)))});
}

std::unique_ptr<ceres::CostFunction> makeGyroCost(const Eigen::Matrix3d& dR_gyro_a_b, double dt_s, double sigma_rad_per_sqrt_s) {
  if (!(dt_s > 0.0) || !(sigma_rad_per_sqrt_s > 0.0))
    throw std::invalid_argument("makeGyroCost: needs dt > 0 and sigma > 0");
  return std::make_unique<ceres::AutoDiffCostFunction<GyroResidual, 3, 3, 3, 3>>(
      new GyroResidual{Eigen::Quaterniond(dR_gyro_a_b).normalized(), dt_s, 1.0 / (sigma_rad_per_sqrt_s * std::sqrt(dt_s))});
}

std::unique_ptr<ceres::CostFunction> makeReprojectionCost(const Eigen::Vector3d& m, double focal_px) {
  return std::make_unique<ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 3, 3, 3>>(
      new ReprojectionResidual{m.head<2>() / m.z(), focal_px});
}

std::unique_ptr<ceres::CostFunction> makeHostedReprojectionCost(const Eigen::Vector3d& m_host, const Eigen::Vector3d& m,
                                                                double focal_px) {
  return std::make_unique<ceres::AutoDiffCostFunction<HostedReprojectionResidual, 2, 3, 3, 3, 3, 1>>(
      new HostedReprojectionResidual{m_host.normalized(), m.head<2>() / m.z(), focal_px});
}

namespace {
void checkIndices(std::size_t cameras, std::size_t points, const std::vector<BaObservation>& observations,
                  const BaHostedPoints* hosted) {
  auto in = [](int i, std::size_t n) { return i >= 0 && i < static_cast<int>(n); };
  for (const auto& ob : observations)
    if (!in(ob.camera, cameras) || !in(ob.point, points))
      throw std::invalid_argument("bundleAdjust: observation index out of range");
  if (!hosted) return;
  for (const auto& hp : hosted->points)
    if (!in(hp.host, cameras) || !(hp.inverse_depth >= 0.0) || !std::isfinite(hp.inverse_depth))
      throw std::invalid_argument("bundleAdjust: hosted point with a host out of range or a negative inverse depth");
  for (const auto& ob : hosted->observations)
    if (!in(ob.camera, cameras) || !in(ob.point, hosted->points.size()) ||
        ob.camera == hosted->points[static_cast<std::size_t>(ob.point)].host)
      throw std::invalid_argument("bundleAdjust: hosted observation out of range or by its own host");
}

/// Beyond the peers (tamar): the position priors and the boat's dynamics (acceleration, crab
/// rate), on cameras the images see (whose positions are in the problem).
void addMotionPriors(ceres::Problem& problem, const std::vector<BaCamera>& cameras, std::vector<Eigen::Vector3d>& p,
                     const BundleAdjustmentOptions& o) {
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    if (!problem.HasParameterBlock(p[i].data())) continue;
    if (cameras[i].p_prior && cameras[i].p_prior_sigma_m > 0.0)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<VectorPriorResidual, 3, 3>(
                                   new VectorPriorResidual{*cameras[i].p_prior, 1.0 / cameras[i].p_prior_sigma_m}),
                               nullptr, p[i].data());
    // The dynamics priors tie three consecutive cameras, all in the problem, in time order.
    const bool triple = i >= 2 && problem.HasParameterBlock(p[i - 1].data()) && problem.HasParameterBlock(p[i - 2].data()) &&
                        cameras[i - 2].t_s < cameras[i - 1].t_s && cameras[i - 1].t_s < cameras[i].t_s;
    if (!triple) continue;
    if (o.accel_sigma_mps2 > 0.0)
      problem.AddResidualBlock(
          makeAccelerationCost(cameras[i - 2].t_s, cameras[i - 1].t_s, cameras[i].t_s, o.accel_sigma_mps2).release(),
          nullptr, p[i - 2].data(), p[i - 1].data(), p[i].data());
    if (o.crab_rate_sigma_rad_per_sqrt_s > 0.0 && !(cameras[i - 2].fixed && cameras[i - 1].fixed && cameras[i].fixed)) {
      // Steps of at least 1 cm (the angle of a null step has no gradient).
      const double step_ab = (cameras[i - 1].pose.p_cam_in_map - cameras[i - 2].pose.p_cam_in_map).head<2>().norm();
      const double step_bc = (cameras[i].pose.p_cam_in_map - cameras[i - 1].pose.p_cam_in_map).head<2>().norm();
      if (step_ab > 0.01 && step_bc > 0.01)
        problem.AddResidualBlock(makeCrabRateCost(cameras[i - 2].t_s, cameras[i - 1].t_s, cameras[i].t_s,
                                                  opticalAxisAzimuth(cameras[i - 1].pose.R_map_cam),
                                                  opticalAxisAzimuth(cameras[i].pose.R_map_cam), o.crab_rate_sigma_rad_per_sqrt_s)
                                     .release(),
                                 nullptr, p[i - 2].data(), p[i - 1].data(), p[i].data());
    }
  }
}

}  // namespace

BaReport bundleAdjust(std::vector<BaCamera>& cameras, std::vector<Eigen::Vector3d>& points,
                      const std::vector<BaObservation>& observations, const BundleAdjustmentOptions& o,
                      GyroBias* gyro_bias, BaHostedPoints* hosted) {
  o.validate();
  checkIndices(cameras.size(), points.size(), observations, hosted);
  BaReport report;
  report.initial_rms_px = rmsPx(cameras, points, observations, o.focal_px);
  if (observations.empty()) return report;

  std::vector<Eigen::Vector3d> aa(cameras.size()), p(cameras.size());
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    aa[i] = angleAxisOf(cameras[i].pose.R_map_cam);
    p[i] = cameras[i].pose.p_cam_in_map;
  }
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (const auto& ob : observations) {
    const auto c = static_cast<std::size_t>(ob.camera);
    problem.AddResidualBlock(makeReprojectionCost(ob.m, o.focal_px).release(), new ceres::HuberLoss(o.huber_px),
                             aa[c].data(), p[c].data(), points[static_cast<std::size_t>(ob.point)].data());
  }
  if (hosted)
    for (const auto& ob : hosted->observations) {
      auto& hp = hosted->points[static_cast<std::size_t>(ob.point)];
      const auto h = static_cast<std::size_t>(hp.host), c = static_cast<std::size_t>(ob.camera);
      problem.AddResidualBlock(makeHostedReprojectionCost(hp.m_host, ob.m, o.focal_px).release(),
                               new ceres::HuberLoss(o.huber_px), aa[h].data(), p[h].data(), aa[c].data(), p[c].data(),
                               &hp.inverse_depth);
      problem.SetParameterLowerBound(&hp.inverse_depth, 0, 0.0);
    }
  addMotionPriors(problem, cameras, p, o);
  // Beyond the peers (tamar): the gyro's relative rotations as priors, with one bias for the window.
  const bool gyro = gyro_bias && o.gyro_noise_rad_per_sqrt_s > 0.0;
  Eigen::Vector3d b = gyro ? gyro_bias->b_cam_radps : Eigen::Vector3d::Zero();
  if (gyro) {
    for (std::size_t i = 1; i < cameras.size(); ++i) {
      const auto &ca = cameras[i - 1], &cb = cameras[i];
      if (!ca.R_map_cam_gyro || !cb.R_map_cam_gyro || !(cb.t_s > ca.t_s) || (ca.fixed && cb.fixed)) continue;
      if (!problem.HasParameterBlock(aa[i - 1].data()) || !problem.HasParameterBlock(aa[i].data())) continue;
      problem.AddResidualBlock(makeGyroCost(ca.R_map_cam_gyro->transpose() * *cb.R_map_cam_gyro, cb.t_s - ca.t_s,
                                            o.gyro_noise_rad_per_sqrt_s)
                                   .release(),
                               nullptr, aa[i - 1].data(), aa[i].data(), b.data());
    }
    if (problem.HasParameterBlock(b.data()))
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<VectorPriorResidual, 3, 3>(
                                   new VectorPriorResidual{gyro_bias->b_cam_radps, 1.0 / o.gyro_bias_sigma_radps}),
                               nullptr, b.data());
  }
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    if (!problem.HasParameterBlock(aa[i].data())) continue;
    const bool hold_rotation = cameras[i].fixed_rotation && !(gyro && cameras[i].R_map_cam_gyro);
    if (cameras[i].fixed || hold_rotation) problem.SetParameterBlockConstant(aa[i].data());
    if (cameras[i].fixed) problem.SetParameterBlockConstant(p[i].data());
    else if (cameras[i].fixed_coordinate >= 0 && cameras[i].fixed_coordinate < 3)
      problem.SetManifold(p[i].data(), new ceres::SubsetManifold(3, {cameras[i].fixed_coordinate}));
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = o.max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    cameras[i].pose.R_map_cam = rotationOf(aa[i]);
    cameras[i].pose.p_cam_in_map = p[i];
  }
  if (gyro && problem.HasParameterBlock(b.data())) gyro_bias->b_cam_radps = b;
  report.iterations = static_cast<int>(summary.iterations.size());
  report.converged = summary.termination_type == ceres::CONVERGENCE;
  report.final_rms_px = rmsPx(cameras, points, observations, o.focal_px);
  return report;
}

}  // namespace tamar::peers
