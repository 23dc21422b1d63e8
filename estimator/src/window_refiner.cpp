#include "tamar/estimator/window_refiner.hpp"

#include <Eigen/Geometry>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "tamar/estimator/epipolar.hpp"
#include "tamar/estimator/so3.hpp"

namespace tamar {

void RefinerOptions::validate() const {
  if (max_iterations < 1) throw std::invalid_argument("RefinerOptions.max_iterations must be >= 1");
  if (!(sigma_bearing_rad > 0.0)) throw std::invalid_argument("RefinerOptions.sigma_bearing_rad must be > 0");
  if (!std::isfinite(rotation_prior_sigma_rad))
    throw std::invalid_argument("RefinerOptions.rotation_prior_sigma_rad must be finite");
  if (!(step_tolerance > 0.0)) throw std::invalid_argument("RefinerOptions.step_tolerance must be > 0");
}

WindowRefiner::WindowRefiner(RefinerOptions options) : options_(options) { options_.validate(); }

namespace {

/// Eq. 16 over a window: the whitened epipolar residuals of the observations plus each free
/// view's rotation and position priors. The free views' 6-vectors (position, rotation) are
/// stacked by slot; fixed views have slot -1.
class Eq16Problem {
 public:
  Eq16Problem(const RefinerOptions& options, std::vector<RefinementView>& views,
              const std::vector<RefinementObservation>& obs, std::vector<int> slot, int nfree)
      : options_(options), views_(views), obs_(obs), slot_(std::move(slot)), dim_(6 * nfree),
        refine_rot_(options.rotation_prior_sigma_rad > 0.0) {
    // Whitening of eq. 16: r ~ |d| * sigma_bearing (|d| from the initial estimate, held constant).
    inv_sigma_.resize(obs.size());
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const double d = (views[static_cast<std::size_t>(obs[i].view)].p_cam_in_world -
                        views[static_cast<std::size_t>(obs[i].home)].p_cam_in_world).norm();
      inv_sigma_[i] = 1.0 / (options_.sigma_bearing_rad * std::max(d, 1e-3));
    }
  }

  /// The cost; with H and g also the Gauss-Newton normal equations.
  double evaluate(Eigen::MatrixXd* H, Eigen::VectorXd* g) const {
    double cost = 0.0;
    if (H) {
      H->setZero(dim_, dim_);
      g->setZero(dim_);
    }
    addObservations(cost, H, g);
    addPriors(cost, H, g);
    return cost;
  }

  /// Applies the step dx to the free views.
  void step(const Eigen::VectorXd& dx) {
    for (std::size_t v = 0; v < views_.size(); ++v) {
      const int s = slot_[v];
      if (s < 0) continue;
      auto& view = views_[v];
      view.p_cam_in_world += dx.segment<3>(6 * s);
      if (refine_rot_) view.R_world_cam = orthonormalize(view.R_world_cam * so3Exp(dx.segment<3>(6 * s + 3)));
    }
  }

 private:
  void addObservations(double& cost, Eigen::MatrixXd* H, Eigen::VectorXd* g) const {
    for (std::size_t i = 0; i < obs_.size(); ++i) {
      const auto& o = obs_[i];
      const auto& vh = views_[static_cast<std::size_t>(o.home)];
      const auto& vc = views_[static_cast<std::size_t>(o.view)];
      Eigen::Matrix<double, 1, 12> J;
      const double r = inv_sigma_[i] * epipolarResidual(vh.R_world_cam, vh.p_cam_in_world, vc.R_world_cam,
                                                        vc.p_cam_in_world, o.m_home, o.m_view, &J);  // eq. 16
      J *= inv_sigma_[i];
      cost += r * r;
      if (!H) continue;
      const int sl[2] = {slot_[static_cast<std::size_t>(o.home)], slot_[static_cast<std::size_t>(o.view)]};
      for (int a = 0; a < 2; ++a) {
        if (sl[a] < 0) continue;
        Eigen::Matrix<double, 1, 6> Ja = J.block<1, 6>(0, 6 * a);
        if (!refine_rot_) Ja.tail<3>().setZero();
        g->segment<6>(6 * sl[a]) += Ja.transpose() * r;
        for (int b = 0; b < 2; ++b) {
          if (sl[b] < 0) continue;
          Eigen::Matrix<double, 1, 6> Jb = J.block<1, 6>(0, 6 * b);
          if (!refine_rot_) Jb.tail<3>().setZero();
          H->block<6, 6>(6 * sl[a], 6 * sl[b]) += Ja.transpose() * Jb;
        }
      }
    }
  }

  void addPriors(double& cost, Eigen::MatrixXd* H, Eigen::VectorXd* g) const {
    for (std::size_t v = 0; v < views_.size(); ++v) {
      const int s = slot_[v];
      if (s < 0) continue;
      const auto& view = views_[v];
      if (refine_rot_) {
        const Eigen::Vector3d e = so3Log(view.R_world_cam_prior.transpose() * view.R_world_cam);
        const double w = 1.0 / options_.rotation_prior_sigma_rad;
        const Eigen::Vector3d r = w * e;
        cost += r.squaredNorm();
        if (H) {
          const Eigen::Matrix3d Jr = w * so3RightJacobianInverse(e);
          H->block<3, 3>(6 * s + 3, 6 * s + 3) += Jr.transpose() * Jr;
          g->segment<3>(6 * s + 3) += Jr.transpose() * r;
        }
      } else if (H) {
        H->block<3, 3>(6 * s + 3, 6 * s + 3) += Eigen::Matrix3d::Identity();  // rotations held: keep H regular
      }
      if (view.p_prior) {
        const Eigen::Matrix3d& L = view.p_prior_sqrt_information;
        const Eigen::Vector3d r = L * (view.p_cam_in_world - *view.p_prior);
        cost += r.squaredNorm();
        if (H) {
          H->block<3, 3>(6 * s, 6 * s) += L.transpose() * L;
          g->segment<3>(6 * s) += L.transpose() * r;
        }
      }
    }
  }

  const RefinerOptions& options_;
  std::vector<RefinementView>& views_;
  const std::vector<RefinementObservation>& obs_;
  std::vector<int> slot_;
  int dim_;
  bool refine_rot_;
  std::vector<double> inv_sigma_;
};

}  // namespace

RefinementResult WindowRefiner::refine(std::vector<RefinementView>& views,
                                       const std::vector<RefinementObservation>& obs) const {
  RefinementResult res;
  const int nv = static_cast<int>(views.size());
  std::vector<int> slot(views.size(), -1);
  int nfree = 0;
  for (int v = 0; v < nv; ++v)
    if (!views[static_cast<std::size_t>(v)].fixed) slot[static_cast<std::size_t>(v)] = nfree++;
  if (nfree == nv) throw std::invalid_argument("WindowRefiner: at least one view must be fixed (eq. 16 gauge)");
  for (const auto& o : obs)
    if (o.home < 0 || o.home >= nv || o.view < 0 || o.view >= nv || o.home == o.view)
      throw std::invalid_argument("WindowRefiner: observation with home " + std::to_string(o.home) + ", view " +
                                  std::to_string(o.view) + " out of range for " + std::to_string(nv) + " views");
  if (nfree == 0) {
    res.ok = true;
    return res;
  }
  Eq16Problem problem(options_, views, obs, std::move(slot), nfree);
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  res.initial_cost = problem.evaluate(nullptr, nullptr);
  double cost = res.initial_cost;
  for (int it = 0; it < options_.max_iterations; ++it) {
    problem.evaluate(&H, &g);
    // Tiny Levenberg damping keeps a rank-deficient window (no parallax) from blowing up.
    H.diagonal().array() += 1e-9 * (1.0 + H.diagonal().array());
    const Eigen::VectorXd dx = -H.ldlt().solve(g);
    if (!dx.allFinite()) break;
    const auto saved = views;
    problem.step(dx);
    const double new_cost = problem.evaluate(nullptr, nullptr);
    res.iterations = it + 1;
    if (!(new_cost <= cost)) {  // Gauss-Newton overshot: keep the previous estimate
      views = saved;
      break;
    }
    cost = new_cost;
    if (dx.norm() < options_.step_tolerance) break;
  }
  res.final_cost = cost;
  res.ok = std::isfinite(cost);
  return res;
}

}  // namespace tamar
