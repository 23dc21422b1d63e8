#include "tamar/peers/map_geometry.hpp"

#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opengv/absolute_pose/CentralAbsoluteAdapter.hpp>
#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/absolute_pose/AbsolutePoseSacProblem.hpp>
#include <opengv/triangulation/methods.hpp>
#include <stdexcept>

namespace tamar::peers {
namespace {
constexpr double kDeg = M_PI / 180.0;

void checkSizes(std::size_t a, std::size_t b, const char* who) {
  if (a != b) throw std::invalid_argument(std::string(who) + ": size mismatch");
}
}  // namespace

void AbsolutePoseOptions::validate() const {
  if (!(threshold_px > 0.0)) throw std::invalid_argument("absolute_pose.threshold_px must be > 0");
  if (!(focal_px > 0.0)) throw std::invalid_argument("absolute_pose.focal_px must be > 0");
  if (max_iterations < 1) throw std::invalid_argument("absolute_pose.max_iterations must be >= 1");
  if (!(confidence > 0.0 && confidence < 1.0)) throw std::invalid_argument("absolute_pose.confidence must be in (0, 1)");
  if (min_inliers < 4) throw std::invalid_argument("absolute_pose.min_inliers must be >= 4");
}

void TriangulationOptions::validate() const {
  if (!(min_parallax_deg > 0.0 && min_parallax_deg < 90.0))
    throw std::invalid_argument("triangulation.min_parallax_deg must be in (0, 90)");
  if (!(max_reprojection_px > 0.0)) throw std::invalid_argument("triangulation.max_reprojection_px must be > 0");
  if (!(focal_px > 0.0)) throw std::invalid_argument("triangulation.focal_px must be > 0");
}

double reprojectionErrorPx(const MapPose& pose, const Eigen::Vector3d& p_in_map, const Eigen::Vector3d& m,
                           double focal_px) {
  const Eigen::Vector3d x = pose.R_map_cam.transpose() * (p_in_map - pose.p_cam_in_map);
  if (!(x.z() > 1e-9)) return std::numeric_limits<double>::infinity();
  return focal_px * (x.head<2>() / x.z() - m.head<2>() / m.z()).norm();
}

std::optional<AbsolutePose> pnpPose(const std::vector<Eigen::Vector3d>& X, const std::vector<Eigen::Vector3d>& m,
                                    const AbsolutePoseOptions& o) {
  o.validate();
  checkSizes(X.size(), m.size(), "pnpPose");
  if (static_cast<int>(X.size()) < o.min_inliers) return std::nullopt;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  obj.reserve(X.size());
  img.reserve(X.size());
  for (std::size_t i = 0; i < X.size(); ++i) {
    obj.emplace_back(X[i].x(), X[i].y(), X[i].z());
    img.emplace_back(m[i].x() / m[i].z(), m[i].y() / m[i].z());
  }
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat rvec, tvec;
  std::vector<int> inl;
  // OpenCV's RANSAC draws from cv::theRNG(), whose state we reset: deterministic.
  cv::theRNG().state = 0x12345678;
  const bool ok = cv::solvePnPRansac(obj, img, K, cv::noArray(), rvec, tvec, false, o.max_iterations,
                                     static_cast<float>(o.threshold_px / o.focal_px), o.confidence, inl,
                                     cv::SOLVEPNP_EPNP);
  if (!ok || static_cast<int>(inl.size()) < o.min_inliers) return std::nullopt;
  std::vector<cv::Point3d> obj_in;
  std::vector<cv::Point2d> img_in;
  for (const int i : inl) {
    obj_in.push_back(obj[static_cast<std::size_t>(i)]);
    img_in.push_back(img[static_cast<std::size_t>(i)]);
  }
  cv::solvePnPRefineLM(obj_in, img_in, K, cv::noArray(), rvec, tvec);
  cv::Mat Rcv;
  cv::Rodrigues(rvec, Rcv);
  Eigen::Matrix3d R_cam_map;
  Eigen::Vector3d t;
  cv::cv2eigen(Rcv, R_cam_map);
  cv::cv2eigen(tvec, t);
  AbsolutePose out;
  out.pose.R_map_cam = R_cam_map.transpose();
  out.pose.p_cam_in_map = -R_cam_map.transpose() * t;
  if (!out.pose.p_cam_in_map.allFinite()) return std::nullopt;
  // Inliers of the refined pose (the RANSAC set, re-scored).
  out.inlier.assign(X.size(), 0);
  for (std::size_t i = 0; i < X.size(); ++i)
    if (reprojectionErrorPx(out.pose, X[i], m[i], o.focal_px) < o.threshold_px) {
      out.inlier[i] = 1;
      ++out.inliers;
    }
  if (out.inliers < o.min_inliers) return std::nullopt;
  return out;
}

std::optional<AbsolutePose> knownRotationPose(const std::vector<Eigen::Vector3d>& X, const std::vector<Eigen::Vector3d>& m,
                                              const Eigen::Matrix3d& R, const AbsolutePoseOptions& o) {
  o.validate();
  checkSizes(X.size(), m.size(), "knownRotationPose");
  if (static_cast<int>(X.size()) < o.min_inliers) return std::nullopt;
  opengv::bearingVectors_t f;
  opengv::points_t pts;
  f.reserve(X.size());
  pts.reserve(X.size());
  for (std::size_t i = 0; i < X.size(); ++i) {
    f.push_back(m[i].normalized());
    pts.push_back(X[i]);
  }
  // OpenGV absolute: the adapter's R is the camera's rotation into the world (R_map_cam).
  opengv::absolute_pose::CentralAbsoluteAdapter adapter(f, pts, R);
  using Problem = opengv::sac_problems::absolute_pose::AbsolutePoseSacProblem;
  auto problem = std::make_shared<Problem>(adapter, Problem::TWOPT, /*randomSeed=*/false);
  opengv::sac::Ransac<Problem> ransac;
  ransac.sac_model_ = problem;
  ransac.threshold_ = 1.0 - std::cos(std::atan(o.threshold_px / o.focal_px));
  ransac.max_iterations_ = o.max_iterations;
  ransac.probability_ = o.confidence;
  if (!ransac.computeModel(0) || static_cast<int>(ransac.inliers_.size()) < o.min_inliers) return std::nullopt;
  // Refit the position on the inliers with R held (OpenGV's own refinement moves R too).
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (const int i : ransac.inliers_) {
    const Eigen::Vector3d b = R * f[static_cast<std::size_t>(i)];
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - b * b.transpose();
    A += P;
    rhs += P * X[static_cast<std::size_t>(i)];
  }
  AbsolutePose out;
  out.pose.R_map_cam = R;
  out.pose.p_cam_in_map = A.ldlt().solve(rhs);
  if (!out.pose.p_cam_in_map.allFinite()) out.pose.p_cam_in_map = ransac.model_coefficients_.col(3);
  out.inlier.assign(X.size(), 0);
  for (std::size_t i = 0; i < X.size(); ++i)
    if (reprojectionErrorPx(out.pose, X[i], m[i], o.focal_px) < o.threshold_px) {
      out.inlier[i] = 1;
      ++out.inliers;
    }
  if (out.inliers < o.min_inliers) return std::nullopt;
  return out;
}

std::vector<std::optional<Eigen::Vector3d>> triangulate(Triangulator method, const MapPose& a, const MapPose& b,
                                                        const std::vector<Eigen::Vector3d>& m_a,
                                                        const std::vector<Eigen::Vector3d>& m_b,
                                                        const TriangulationOptions& o) {
  o.validate();
  checkSizes(m_a.size(), m_b.size(), "triangulate");
  std::vector<std::optional<Eigen::Vector3d>> out(m_a.size());
  if (m_a.empty()) return out;
  std::vector<Eigen::Vector3d> X(m_a.size());
  if (method == Triangulator::kOpenCv) {
    // Projection matrices P = [R_cam_map | -R_cam_map p] on normalised coordinates.
    auto projection = [](const MapPose& p) {
      Eigen::Matrix<double, 3, 4> P;
      P.leftCols<3>() = p.R_map_cam.transpose();
      P.col(3) = -p.R_map_cam.transpose() * p.p_cam_in_map;
      cv::Mat out_cv;
      cv::eigen2cv(P, out_cv);
      return out_cv;
    };
    cv::Mat xa(2, static_cast<int>(m_a.size()), CV_64F), xb(2, static_cast<int>(m_a.size()), CV_64F);
    for (std::size_t i = 0; i < m_a.size(); ++i) {
      xa.at<double>(0, static_cast<int>(i)) = m_a[i].x() / m_a[i].z();
      xa.at<double>(1, static_cast<int>(i)) = m_a[i].y() / m_a[i].z();
      xb.at<double>(0, static_cast<int>(i)) = m_b[i].x() / m_b[i].z();
      xb.at<double>(1, static_cast<int>(i)) = m_b[i].y() / m_b[i].z();
    }
    cv::Mat Xh;
    cv::triangulatePoints(projection(a), projection(b), xa, xb, Xh);
    for (std::size_t i = 0; i < m_a.size(); ++i) {
      const int c = static_cast<int>(i);
      const double w = Xh.at<double>(3, c);
      X[i] = std::abs(w) > 1e-12
                 ? Eigen::Vector3d(Eigen::Vector3d(Xh.at<double>(0, c), Xh.at<double>(1, c), Xh.at<double>(2, c)) / w)
                 : Eigen::Vector3d::Constant(std::nan(""));
    }
  } else {
    // OpenGV relative: viewpoint 1 = a, t12 = b's position in a, R12 = rotation of b into a.
    opengv::bearingVectors_t fa, fb;
    for (std::size_t i = 0; i < m_a.size(); ++i) {
      fa.push_back(m_a[i].normalized());
      fb.push_back(m_b[i].normalized());
    }
    const Eigen::Matrix3d R12 = a.R_map_cam.transpose() * b.R_map_cam;
    const Eigen::Vector3d t12 = a.R_map_cam.transpose() * (b.p_cam_in_map - a.p_cam_in_map);
    opengv::relative_pose::CentralRelativeAdapter adapter(fa, fb, t12, R12);
    for (std::size_t i = 0; i < m_a.size(); ++i)
      X[i] = a.R_map_cam * opengv::triangulation::triangulate2(adapter, i) + a.p_cam_in_map;
  }
  const double cos_min = std::cos(o.min_parallax_deg * kDeg);
  for (std::size_t i = 0; i < m_a.size(); ++i) {
    if (!X[i].allFinite()) continue;
    const Eigen::Vector3d ra = (X[i] - a.p_cam_in_map).normalized(), rb = (X[i] - b.p_cam_in_map).normalized();
    if (ra.dot(rb) > cos_min) continue;
    if (reprojectionErrorPx(a, X[i], m_a[i], o.focal_px) > o.max_reprojection_px) continue;
    if (reprojectionErrorPx(b, X[i], m_b[i], o.focal_px) > o.max_reprojection_px) continue;
    out[i] = X[i];
  }
  return out;
}

}  // namespace tamar::peers
