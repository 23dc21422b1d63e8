#include "tamar/synthetic/plane_sequence.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

#include "tamar/estimator/so3.hpp"

namespace tamar::synthetic {

void PlaneSequenceOptions::validate() const {
  auto bad = [](const char* f, const char* why) {
    throw std::invalid_argument(std::string("PlaneSequenceOptions.") + f + " " + why);
  };
  if (!(duration_s > 0.0)) bad("duration_s", "must be > 0");
  if (!(frame_rate_hz > 0.0) || !(imu_rate_hz >= frame_rate_hz)) bad("frame_rate_hz/imu_rate_hz", "need 0 < frame <= imu");
  if (!(gps_rate_hz > 0.0)) bad("gps_rate_hz", "must be > 0");
  if (plane_depths_m.empty()) bad("plane_depths_m", "must not be empty");
  for (double d : plane_depths_m)
    if (!(d > 1.0)) bad("plane_depths_m", "each depth must be > 1 m");
  if (!(image_noise_grey >= 0.0)) bad("image_noise_grey", "must be >= 0");
  camera.validate();
}

Eigen::Matrix3d planeSequenceRotation(const PlaneSequenceOptions& o, double t) {
  const double w = 2.0 * M_PI;
  const Eigen::Vector3d rv(o.pitch_amplitude_rad * std::sin(w * 0.23 * t + 0.4),
                           o.yaw_amplitude_rad * std::sin(w * 0.11 * t + 1.1),
                           o.roll_amplitude_rad * std::sin(w * 0.31 * t));
  return so3Exp(rv);
}

Eigen::Vector3d planeSequencePosition(const PlaneSequenceOptions& o, double t) {
  return {o.speed_mps * t, o.heave_amplitude_m * std::sin(2.0 * M_PI * 0.27 * t),
          0.3 * o.heave_amplitude_m * std::sin(2.0 * M_PI * 0.13 * t + 0.5)};
}


namespace {

/// A textured strip at one depth.
struct Plane {
  double depth, scale, x0, y0;
  cv::Mat tex;
};

/// One textured strip per depth: it covers its image band at t = 0 with a margin, and is wide
/// enough for the whole motion. One texel ~ one image pixel at that depth.
std::vector<Plane> texturedPlanes(const PlaneSequenceOptions& o, std::mt19937_64& rng) {
  const PinholeRadtan& cam = o.camera;
  std::vector<Plane> planes;
  const int nb = static_cast<int>(o.plane_depths_m.size());
  const double travel = o.speed_mps * o.duration_s;
  for (int k = 0; k < nb; ++k) {
    Plane p;
    p.depth = o.plane_depths_m[static_cast<std::size_t>(k)];
    p.scale = p.depth / cam.fx_px;
    const double r0 = static_cast<double>(k) * cam.height_px / nb - 40.0, r1 = static_cast<double>(k + 1) * cam.height_px / nb + 40.0;
    p.y0 = (r0 - cam.cy_px) / cam.fy_px * p.depth;
    const double y1 = (r1 - cam.cy_px) / cam.fy_px * p.depth;
    p.x0 = (-60.0 - cam.cx_px) / cam.fx_px * p.depth;
    const double x1 = (cam.width_px + 60.0 - cam.cx_px) / cam.fx_px * p.depth + travel + 1.0;
    const int w = static_cast<int>(std::ceil((x1 - p.x0) / p.scale));
    const int h = static_cast<int>(std::ceil((y1 - p.y0) / p.scale));
    cv::Mat noise(h, w, CV_32FC1);
    std::normal_distribution<float> N(0.0f, 1.0f);
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) noise.at<float>(r, c) = N(rng);
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
    cv::normalize(noise, noise, 20.0, 235.0, cv::NORM_MINMAX);
    noise.convertTo(p.tex, CV_8UC1);
    planes.push_back(p);
  }
  return planes;
}

constexpr int kNoiseMargin = 97;

/// Image noise: one seeded Gaussian field drawn once, read at a fresh seeded offset per frame
/// (drawing 480k normals per frame would dominate the generator's cost).
cv::Mat imageNoiseField(const PlaneSequenceOptions& o, std::mt19937_64& rng) {
  std::normal_distribution<double> Ng(0.0, 1.0);
  cv::Mat noise_field(o.camera.height_px + kNoiseMargin, o.camera.width_px + kNoiseMargin, CV_16SC1);
  for (int r = 0; r < noise_field.rows; ++r)
    for (int c = 0; c < noise_field.cols; ++c)
      noise_field.at<short>(r, c) = static_cast<short>(std::lround(Ng(rng) * o.image_noise_grey));
  return noise_field;
}

/// The planes seen from (R_wc, p_wc), far to near (painter's order).
cv::Mat renderPlanes(const PinholeRadtan& cam, const std::vector<Plane>& planes, const Eigen::Matrix3d& R_wc,
                     const Eigen::Vector3d& p_wc) {
  Eigen::Matrix3d K;
  K << cam.fx_px, 0, cam.cx_px, 0, cam.fy_px, cam.cy_px, 0, 0, 1;
  cv::Mat img(cam.height_px, cam.width_px, CV_8UC1, cv::Scalar(128));
  for (const Plane& p : planes) {
    // Texel (u, v) -> X_world = (x0 + u s, y0 + v s, depth); pixel ~ K R_cw (X - p).
    Eigen::Matrix3d A;
    A.col(0) = Eigen::Vector3d(p.scale, 0, 0);
    A.col(1) = Eigen::Vector3d(0, p.scale, 0);
    A.col(2) = Eigen::Vector3d(p.x0, p.y0, p.depth) - p_wc;
    const Eigen::Matrix3d H = K * R_wc.transpose() * A;
    cv::Mat Hcv(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Hcv.at<double>(r, c) = H(r, c);
    cv::Mat warped, mask;
    cv::warpPerspective(p.tex, warped, Hcv, img.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::warpPerspective(cv::Mat(p.tex.size(), CV_8UC1, cv::Scalar(255)), mask, Hcv, img.size(), cv::INTER_NEAREST,
                        cv::BORDER_CONSTANT, cv::Scalar(0));
    warped.copyTo(img, mask);
  }
  return img;
}

/// Gyro: w_imu = Log(R_world_imu(t - h)^T R_world_imu(t + h)) / 2h, R_world_imu = R_world_cam R_cam_imu.
void addImuSamples(const PlaneSequenceOptions& o, PlaneSequence& seq) {
  const int n_imu = static_cast<int>(std::floor(o.duration_s * o.imu_rate_hz)) + 1;
  const double h = 1e-4;
  for (int i = 0; i < n_imu; ++i) {
    const double t = i / o.imu_rate_hz;
    const Eigen::Matrix3d Ra = planeSequenceRotation(o, t - h) * o.R_cam_imu;
    const Eigen::Matrix3d Rb = planeSequenceRotation(o, t + h) * o.R_cam_imu;
    ImuSample s;
    s.t_ns = secondsToNs(t);
    s.gyro_radps = so3Log(Ra.transpose() * Rb) / (2.0 * h);
    // Generator world: y down, so gravity specific force points along world -y.
    s.accel_mps2 = (planeSequenceRotation(o, t) * o.R_cam_imu).transpose() * Eigen::Vector3d(0, -9.80665, 0);
    s.sequence = static_cast<std::uint32_t>(i);
    seq.imu.push_back(s);
  }
}

void addGpsFixes(const PlaneSequenceOptions& o, PlaneSequence& seq) {
  const int n_gps = static_cast<int>(std::floor(o.duration_s * o.gps_rate_hz)) + 1;
  for (int i = 0; i < n_gps; ++i) {
    const double t = i / o.gps_rate_hz;
    seq.gps_t_ns.push_back(secondsToNs(t));
    seq.gps_p_in_world.push_back(planeSequencePosition(o, t));
    const Eigen::Vector3d v = (planeSequencePosition(o, t + 1e-3) - planeSequencePosition(o, t - 1e-3)) / 2e-3;
    seq.gps_speed_mps.push_back(v.head<2>().norm());
    // Course over ground: clockwise from north, ENU x east, y north, in [0, 360).
    double course = std::atan2(v.x(), v.y()) * 180.0 / M_PI;
    if (course < 0.0) course += 360.0;
    if (course >= 360.0) course -= 360.0;
    seq.gps_course_deg.push_back(course);
  }
}

}  // namespace

PlaneSequence makePlaneSequence(const PlaneSequenceOptions& o) {
  o.validate();
  PlaneSequence seq;
  seq.camera = o.camera;
  const PinholeRadtan& cam = o.camera;
  std::mt19937_64 rng(o.seed);
  const std::vector<Plane> planes = texturedPlanes(o, rng);
  const int n_frames = static_cast<int>(std::floor(o.duration_s * o.frame_rate_hz)) + 1;
  const cv::Mat noise_field = imageNoiseField(o, rng);
  std::uniform_int_distribution<int> offset(0, kNoiseMargin - 1);
  for (int f = 0; f < n_frames; ++f) {
    const double t = f / o.frame_rate_hz;
    const Eigen::Matrix3d R_wc = planeSequenceRotation(o, t);
    const Eigen::Vector3d p_wc = planeSequencePosition(o, t);
    cv::Mat img = renderPlanes(cam, planes, R_wc, p_wc);
    if (o.image_noise_grey > 0.0) {
      const int ox = offset(rng), oy = offset(rng);
      const cv::Mat n = noise_field(cv::Rect(ox, oy, cam.width_px, cam.height_px));
      cv::Mat img16;
      img.convertTo(img16, CV_16SC1);
      img16 += n;
      img16.convertTo(img, CV_8UC1);  // saturates
    }
    CameraFrame fr;
    fr.t_ns = secondsToNs(t);
    fr.frame_id = static_cast<std::uint64_t>(f);
    fr.image = img;
    seq.frames.push_back(fr);
    seq.R_world_cam.push_back(R_wc);
    seq.p_cam_in_world.push_back(p_wc);
  }
  addImuSamples(o, seq);
  addGpsFixes(o, seq);
  return seq;
}

}  // namespace tamar::synthetic
