// CameraSensor: the Flea3's sensor over an ideal rendered frame. Order as in a camera: motion
// during the exposure, the lens (optical blur, vignetting), then the sensor (gain, shot and read
// noise, 8-bit quantisation).
#include "tamar/scenes/camera_sensor.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "tamar/scenes/renderer.hpp"

namespace tamar::scenes {

Eigen::Isometry3d exposureMotion(const Eigen::Isometry3d& T_world_cam_a, double t_a_s,
                                 const Eigen::Isometry3d& T_world_cam_b, double t_b_s, double exposure_s) {
  if (!(t_b_s > t_a_s) || !(exposure_s > 0.0)) return Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d d = T_world_cam_a.inverse() * T_world_cam_b;
  const double f = exposure_s / (t_b_s - t_a_s);
  const Eigen::AngleAxisd aa(d.linear());
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::AngleAxisd(aa.angle() * f, aa.axis()).toRotationMatrix();
  out.translation() = d.translation() * f;
  return out;
}

CameraSensor::CameraSensor(const sim::CameraSensorOptions& options, const PinholeRadtan& camera, std::uint64_t seed)
    : o_(options), camera_(camera), seed_(seed) {
  o_.validate();
  camera_.validate();
  const int W = camera_.width_px, H = camera_.height_px;
  vignette_.create(H, W, CV_32F);
  const double rmax2 = std::max({std::pow(camera_.cx_px, 2) + std::pow(camera_.cy_px, 2),
                                 std::pow(W - 1 - camera_.cx_px, 2) + std::pow(camera_.cy_px, 2),
                                 std::pow(camera_.cx_px, 2) + std::pow(H - 1 - camera_.cy_px, 2),
                                 std::pow(W - 1 - camera_.cx_px, 2) + std::pow(H - 1 - camera_.cy_px, 2)});
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const double r2 = (std::pow(u - camera_.cx_px, 2) + std::pow(v - camera_.cy_px, 2)) / rmax2;
      vignette_.at<float>(v, u) = static_cast<float>(1.0 - o_.vignetting * r2);
    }
  std::mt19937_64 rng(seed ^ 0x5eed5e11507a11ull);
  std::normal_distribution<float> n01(0.0f, 1.0f);
  normals_.resize(std::size_t{1} << 20);
  for (auto& z : normals_) z = n01(rng);
}

double CameraSensor::noiseSigma(double level, double gain) const {
  // level = 255 G L with L the fraction of the full well: shot variance (255 G)^2 L / FW, read
  // variance (255 G read / FW)^2, in grey levels.
  const double k = 255.0 * gain / o_.full_well_e;
  return std::sqrt(k * std::max(level, 0.0) + std::pow(k * o_.read_noise_e, 2));
}

cv::Mat CameraSensor::motionBlur(const cv::Mat& bgr, const cv::Mat& depth_m, const Eigen::Isometry3d& T_start_end,
                                 double* max_px) const {
  *max_px = 0.0;
  // Half the motion each side of mid-exposure (the frame's pose).
  const Eigen::AngleAxisd aa(T_start_end.linear());
  Eigen::Isometry3d Hh = Eigen::Isometry3d::Identity();
  Hh.linear() = Eigen::AngleAxisd(0.5 * aa.angle(), aa.axis()).toRotationMatrix();
  Hh.translation() = 0.5 * T_start_end.translation();
  const Eigen::Isometry3d Hs = Hh, He = Hh.inverse();  // mid-cam point -> start cam, end cam
  // Streaks on a coarse grid (blur varies smoothly but for depth edges), enlarged to the image.
  constexpr int kStep = 4;
  const int W = bgr.cols, H = bgr.rows, gw = (W + kStep - 1) / kStep + 1, gh = (H + kStep - 1) / kStep + 1;
  cv::Mat fx(gh, gw, CV_32F), fy(gh, gw, CV_32F);
  const double f_x = camera_.fx_px, f_y = camera_.fy_px, c_x = camera_.cx_px, c_y = camera_.cy_px;
  for (int j = 0; j < gh; ++j)
    for (int i = 0; i < gw; ++i) {
      const int u = std::min(i * kStep, W - 1), v = std::min(j * kStep, H - 1);
      double d = depth_m.empty() ? 1e9 : depth_m.at<float>(v, u);
      if (!std::isfinite(d)) d = 1e9;
      const Eigen::Vector3d X = d * Eigen::Vector3d((u - c_x) / f_x, (v - c_y) / f_y, 1.0);
      const Eigen::Vector3d a = Hs * X, b = He * X;
      const double za = std::max(a.z(), 0.05), zb = std::max(b.z(), 0.05);
      const double dx = f_x * (b.x() / zb - a.x() / za), dy = f_y * (b.y() / zb - a.y() / za);
      fx.at<float>(j, i) = static_cast<float>(std::clamp(dx, -40.0, 40.0));
      fy.at<float>(j, i) = static_cast<float>(std::clamp(dy, -40.0, 40.0));
      *max_px = std::max(*max_px, std::hypot(std::clamp(dx, -40.0, 40.0), std::clamp(dy, -40.0, 40.0)));
    }
  if (*max_px < 0.3) return bgr;
  cv::Mat flow_x, flow_y;
  cv::resize(fx, flow_x, cv::Size(gw * kStep, gh * kStep), 0, 0, cv::INTER_LINEAR);
  cv::resize(fy, flow_y, cv::Size(gw * kStep, gh * kStep), 0, 0, cv::INTER_LINEAR);
  flow_x = flow_x(cv::Rect(0, 0, W, H));
  flow_y = flow_y(cv::Rect(0, 0, W, H));
  // A box streak per 32 x 32 block: the average of n samples along the image motion (uniform in
  // time), n from the block's longest streak; blocks that move < 0.3 px are left sharp.
  constexpr int kBlock = 32;
  cv::Mat out = bgr.clone();
  const int bw = (W + kBlock - 1) / kBlock, bh = (H + kBlock - 1) / kBlock;
  cv::parallel_for_(cv::Range(0, bw * bh), [&](const cv::Range& range) {
    cv::Mat mx, my, sample, acc;
    for (int b = range.start; b < range.end; ++b) {
      const cv::Rect roi((b % bw) * kBlock, (b / bw) * kBlock, 0, 0);
      const cv::Rect r(roi.x, roi.y, std::min(kBlock, W - roi.x), std::min(kBlock, H - roi.y));
      double mxv = 0.0;
      for (int v = r.y; v < r.y + r.height; v += kStep / 2)
        for (int u = r.x; u < r.x + r.width; u += kStep / 2)
          mxv = std::max(mxv, static_cast<double>(std::hypot(flow_x.at<float>(v, u), flow_y.at<float>(v, u))));
      mxv = std::max({mxv, static_cast<double>(std::hypot(flow_x.at<float>(r.y + r.height - 1, r.x + r.width - 1),
                                                           flow_y.at<float>(r.y + r.height - 1, r.x + r.width - 1)))});
      if (mxv < 0.3) continue;
      const int n = std::clamp(static_cast<int>(std::ceil(mxv)) + 1, 2, 24);
      mx.create(r.size(), CV_32F);
      my.create(r.size(), CV_32F);
      acc.create(r.size(), CV_32FC3);
      acc.setTo(cv::Scalar::all(0));
      for (int k = 0; k < n; ++k) {
        const float s = static_cast<float>(k) / (n - 1) - 0.5f;
        for (int v = 0; v < r.height; ++v) {
          const float* px = flow_x.ptr<float>(r.y + v) + r.x;
          const float* py = flow_y.ptr<float>(r.y + v) + r.x;
          float* ox = mx.ptr<float>(v);
          float* oy = my.ptr<float>(v);
          for (int u = 0; u < r.width; ++u) ox[u] = r.x + u + s * px[u], oy[u] = r.y + v + s * py[u];
        }
        cv::remap(bgr, sample, mx, my, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
        cv::accumulate(sample, acc);
      }
      cv::Mat dst = out(r);
      acc.convertTo(dst, CV_8UC3, 1.0 / n);
    }
  });
  return out;
}

ExposureReport CameraSensor::expose(RenderedFrame& frame, double t_s, const Eigen::Isometry3d& T_start_end) {
  ExposureReport rep;
  if (!o_.enabled) {
    rep.gain = 1.0;
    return rep;
  }
  if (frame.bgr.size() != vignette_.size() || frame.bgr.type() != CV_8UC3)
    throw std::invalid_argument("CameraSensor::expose: frame size differs from the camera's");
  cv::Mat img = frame.bgr;
  if (o_.motion_blur) img = motionBlur(img, frame.depth_m, T_start_end, &rep.blur_max_px);
  if (o_.psf_sigma_px > 0.05) cv::GaussianBlur(img, img, cv::Size(0, 0), o_.psf_sigma_px);

  // Auto exposure: the gain that brings the mean (vignetted) grey level to the target, followed
  // with a first-order lag; the first frame starts settled.
  double gain = o_.gain;
  if (o_.auto_exposure) {
    cv::Mat small, grey;
    cv::resize(img, small, cv::Size(), 0.125, 0.125, cv::INTER_AREA);
    cv::cvtColor(small, grey, cv::COLOR_BGR2GRAY);
    cv::Mat vs;
    cv::resize(vignette_, vs, small.size(), 0, 0, cv::INTER_AREA);
    grey.convertTo(grey, CV_32F);
    const double mean = std::max(cv::mean(grey.mul(vs))[0] / 255.0, 1e-3);
    const double target = std::clamp(o_.ae_target / mean, o_.gain_min, o_.gain_max);
    if (gain_ < 0.0 || !(t_s > last_t_s_)) gain_ = target;
    else gain_ += (target - gain_) * (o_.ae_time_constant_s > 0 ? 1.0 - std::exp(-(t_s - last_t_s_) / o_.ae_time_constant_s) : 1.0);
    gain = gain_;
  }
  last_t_s_ = t_s;
  rep.gain = gain;

  // Noise, seeded per frame: rows draw offsets into the N(0,1) table.
  rep.noise_seed = seed_ * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint64_t>(std::llround(t_s * 1e6));
  std::mt19937_64 rng(rep.noise_seed);
  const int W = img.cols, H = img.rows;
  std::vector<std::size_t> offsets(static_cast<std::size_t>(H));
  std::uniform_int_distribution<std::size_t> pick(0, normals_.size() - 3 * static_cast<std::size_t>(W) - 1);
  for (auto& off : offsets) off = pick(rng);
  constexpr int kLut = 1024;  // sigma by level, 0..255 in quarter grey levels
  std::vector<float> lut(kLut);
  for (int i = 0; i < kLut; ++i) lut[i] = static_cast<float>(noiseSigma(i * 255.0 / (kLut - 1), gain));
  cv::Mat out(H, W, CV_8UC3);
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& r) {
    for (int v = r.start; v < r.end; ++v) {
      const std::uint8_t* in = img.ptr<std::uint8_t>(v);
      const float* vig = vignette_.ptr<float>(v);
      std::uint8_t* o = out.ptr<std::uint8_t>(v);
      const float* z = normals_.data() + offsets[static_cast<std::size_t>(v)];
      for (int i = 0; i < 3 * W; ++i) {
        const float level = static_cast<float>(gain) * vig[i / 3] * in[i];
        const float lc = std::min(level, 255.0f);
        const float sigma = lut[static_cast<int>(lc * ((kLut - 1) / 255.0f) + 0.5f)];
        o[i] = cv::saturate_cast<std::uint8_t>(level + sigma * z[i]);
      }
    }
  });
  frame.bgr = out;
  cv::cvtColor(frame.bgr, frame.grey, cv::COLOR_BGR2GRAY);
  return rep;
}

}  // namespace tamar::scenes
