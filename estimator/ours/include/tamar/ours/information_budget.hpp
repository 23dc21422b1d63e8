// How much of a keyframe's position came from the images: the marginal information of the newest
// camera position in the local bundle adjustment's window, with every residual and with the priors
// alone (the GPS track, the boat's dynamics, the held gauge), along and across the direction of
// travel. share_images = 1 - I_priors / I_all (0: the priors carry the estimate; ~1: the images do).
//
// Written by hand (no library computes it): the Gauss-Newton information J^T J of the reprojection
// residuals (Huber-weighted at the solution, rotations held: tamar takes them from the gyro), with
// the map points eliminated by their Schur complement, plus the priors' J^T J; the newest camera's
// 3x3 block of the inverse is its marginal covariance.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "tamar/peers/bundle_adjustment.hpp"

namespace tamar::ours {

struct InformationShare {
  double along_images = 0.0;  ///< share of the along-track information from the images, [0, 1]
  double cross_images = 0.0;  ///< across the track (horizontal)
  double sigma_along_m = 0.0; ///< marginal standard deviation with every residual (m, relative to the held gauge)
  double sigma_cross_m = 0.0;
};

/// `direction_world`: the horizontal direction of travel (need not be unit). nullopt when the
/// newest camera is held, has no free position, or the information is singular.
std::optional<InformationShare> newestPositionShare(const std::vector<peers::BaCamera>& cameras,
                                                    const std::vector<Eigen::Vector3d>& points,
                                                    const std::vector<peers::BaObservation>& observations,
                                                    const peers::BundleAdjustmentOptions& options,
                                                    const Eigen::Vector3d& direction_world);

}  // namespace tamar::ours
