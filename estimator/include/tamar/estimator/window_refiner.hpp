// Refinement over a sliding window (paper section III-C, eq. 16): Gauss-Newton on the sum of
// squared epipolar constraints of the last few (usually 3) views, at least one pose fixed.
//
// Beyond the paper: the gyro orientation of each free view enters as a prior (Log(R_gyro^T R) /
// sigma), and an optional position prior per view keeps directions the geometry leaves
// unobservable (collinear motion) at the prediction instead of letting them wander.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

namespace tamar {

struct RefinerOptions {
  int max_iterations = 5;
  double sigma_bearing_rad = 1.5e-3;      ///< image noise as a bearing angle (1 px / 660 px)
  double rotation_prior_sigma_rad = 3e-3; ///< trust in the gyro orientation; <= 0: rotations held fixed
  double step_tolerance = 1e-9;           ///< stop when |dx| falls below this

  void validate() const;  ///< throws std::invalid_argument naming the field
};

struct RefinementView {
  Eigen::Matrix3d R_world_cam = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_cam_in_world = Eigen::Vector3d::Zero();
  bool fixed = false;
  Eigen::Matrix3d R_world_cam_prior = Eigen::Matrix3d::Identity();  ///< gyro orientation
  std::optional<Eigen::Vector3d> p_prior;  ///< optional position prior
  Eigen::Matrix3d p_prior_sqrt_information = Eigen::Matrix3d::Identity();  ///< L, L^T L = Sigma^-1 (1/m)
};

struct RefinementObservation {
  int home = 0;  ///< index of the home view
  int view = 0;  ///< index of the observing view (!= home)
  Eigen::Vector3d m_home = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d m_view = Eigen::Vector3d::UnitZ();
};

struct RefinementResult {
  int iterations = 0;
  double initial_cost = 0.0;  ///< whitened, including priors
  double final_cost = 0.0;
  bool ok = false;
};

class WindowRefiner {
 public:
  explicit WindowRefiner(RefinerOptions options = {});
  /// Refines the free views in place. Needs at least one fixed view; throws std::invalid_argument
  /// otherwise or on an out-of-range index.
  RefinementResult refine(std::vector<RefinementView>& views, const std::vector<RefinementObservation>& obs) const;

 private:
  RefinerOptions options_;
};

}  // namespace tamar
