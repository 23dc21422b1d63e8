#include "tamar/peers/relative_motion.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/relative_pose/TranslationOnlySacProblem.hpp>
#include <stdexcept>

namespace tamar::peers {

void EssentialOptions::validate() const {
  if (!(threshold_px > 0.0)) throw std::invalid_argument("essential5pt.threshold_px must be > 0");
  if (!(focal_px > 0.0)) throw std::invalid_argument("essential5pt.focal_px must be > 0");
  if (!(confidence > 0.0 && confidence < 1.0)) throw std::invalid_argument("essential5pt.confidence must be in (0, 1)");
  if (max_iterations < 1) throw std::invalid_argument("essential5pt.max_iterations must be >= 1");
  if (min_inliers < 5) throw std::invalid_argument("essential5pt.min_inliers must be >= 5");
  if (!(distance_thresh_baselines > 1.0)) throw std::invalid_argument("essential5pt.distance_thresh_baselines must be > 1");
}

void TranslationOnlyOptions::validate() const {
  if (!(threshold_px > 0.0)) throw std::invalid_argument("opengv2pt.threshold_px must be > 0");
  if (!(focal_px > 0.0)) throw std::invalid_argument("opengv2pt.focal_px must be > 0");
  if (!(probability > 0.0 && probability < 1.0)) throw std::invalid_argument("opengv2pt.probability must be in (0, 1)");
  if (max_iterations < 1) throw std::invalid_argument("opengv2pt.max_iterations must be >= 1");
  if (min_inliers < 2) throw std::invalid_argument("opengv2pt.min_inliers must be >= 2");
}

std::optional<RelativeMotion> essentialRelativeMotion(const std::vector<Eigen::Vector3d>& m_prev,
                                                      const std::vector<Eigen::Vector3d>& m_cur,
                                                      const EssentialOptions& o) {
  o.validate();
  if (m_prev.size() != m_cur.size()) throw std::invalid_argument("essentialRelativeMotion: size mismatch");
  if (static_cast<int>(m_prev.size()) < o.min_inliers) return std::nullopt;
  std::vector<cv::Point2d> p1, p2;
  p1.reserve(m_prev.size());
  p2.reserve(m_cur.size());
  for (std::size_t i = 0; i < m_prev.size(); ++i) {
    p1.emplace_back(m_prev[i].x() / m_prev[i].z(), m_prev[i].y() / m_prev[i].z());
    p2.emplace_back(m_cur[i].x() / m_cur[i].z(), m_cur[i].y() / m_cur[i].z());
  }
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat mask;
  // OpenCV's RANSAC draws from its own cv::RNG with a fixed state: deterministic.
  const cv::Mat E = cv::findEssentialMat(p1, p2, K, cv::RANSAC, o.confidence, o.threshold_px / o.focal_px, o.max_iterations, mask);
  if (E.rows != 3 || E.cols != 3) return std::nullopt;  // degenerate or several solutions stacked
  cv::Mat R, t;
  cv::Mat triangulated;
  const int good = cv::recoverPose(E, p1, p2, K, R, t, o.distance_thresh_baselines, mask, triangulated);
  if (good < o.min_inliers) return std::nullopt;
  Eigen::Matrix3d R_cur_prev;
  Eigen::Vector3d t_cur;
  cv::cv2eigen(R, R_cur_prev);
  cv::cv2eigen(t, t_cur);
  // recoverPose: x_cur = R x_prev + t, i.e. T_cur_prev = [R | t].
  RelativeMotion out;
  out.R_prev_cur = R_cur_prev.transpose();
  out.p_cur_in_prev_dir = (-R_cur_prev.transpose() * t_cur).normalized();
  out.inliers = good;
  out.inlier.assign(m_prev.size(), 0);
  for (int i = 0; i < mask.rows * mask.cols; ++i) out.inlier[static_cast<std::size_t>(i)] = mask.at<uchar>(i) != 0;
  return out;
}

std::optional<RelativeMotion> translationOnlyRelativeMotion(const std::vector<Eigen::Vector3d>& m_prev,
                                                            const std::vector<Eigen::Vector3d>& m_cur,
                                                            const Eigen::Matrix3d& R_prev_cur,
                                                            const TranslationOnlyOptions& o) {
  o.validate();
  if (m_prev.size() != m_cur.size()) throw std::invalid_argument("translationOnlyRelativeMotion: size mismatch");
  if (static_cast<int>(m_prev.size()) < o.min_inliers) return std::nullopt;
  opengv::bearingVectors_t f1, f2;
  f1.reserve(m_prev.size());
  f2.reserve(m_cur.size());
  for (std::size_t i = 0; i < m_prev.size(); ++i) {
    f1.push_back(m_prev[i].normalized());
    f2.push_back(m_cur[i].normalized());
  }
  // OpenGV: R12 rotates viewpoint-2 vectors into viewpoint 1, t12 is viewpoint 2's position in 1.
  opengv::relative_pose::CentralRelativeAdapter adapter(f1, f2, R_prev_cur);
  using Problem = opengv::sac_problems::relative_pose::TranslationOnlySacProblem;
  auto problem = std::make_shared<Problem>(adapter, /*randomSeed=*/false);
  opengv::sac::Ransac<Problem> ransac;
  ransac.sac_model_ = problem;
  ransac.threshold_ = 1.0 - std::cos(std::atan(o.threshold_px / o.focal_px));
  ransac.max_iterations_ = o.max_iterations;
  ransac.probability_ = o.probability;
  if (!ransac.computeModel(0)) return std::nullopt;
  if (static_cast<int>(ransac.inliers_.size()) < o.min_inliers) return std::nullopt;
  Eigen::Vector3d t = ransac.model_coefficients_.col(3);
  if (!(t.norm() > 0.0) || !t.allFinite()) return std::nullopt;
  // Refit on all inliers with the rotation held fixed (OpenGV's own refinement would move the
  // rotation too): each correspondence says t is orthogonal to n = f1 x R12 f2, so t is the
  // least singular vector of the stacked n's; keep the RANSAC model's sign.
  Eigen::MatrixXd N(ransac.inliers_.size(), 3);
  for (std::size_t k = 0; k < ransac.inliers_.size(); ++k) {
    const auto i = static_cast<std::size_t>(ransac.inliers_[k]);
    N.row(static_cast<Eigen::Index>(k)) = f1[i].cross(R_prev_cur * f2[i]).transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(N, Eigen::ComputeFullV);
  Eigen::Vector3d t_refit = svd.matrixV().col(2);
  if (t_refit.dot(t) < 0.0) t_refit = -t_refit;
  if (t_refit.allFinite()) t = t_refit;
  RelativeMotion out;
  out.R_prev_cur = R_prev_cur;
  out.p_cur_in_prev_dir = t.normalized();
  out.inliers = static_cast<int>(ransac.inliers_.size());
  out.inlier.assign(m_prev.size(), 0);
  for (const int i : ransac.inliers_) out.inlier[static_cast<std::size_t>(i)] = 1;
  return out;
}

}  // namespace tamar::peers
