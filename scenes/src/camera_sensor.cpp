// CameraSensor: the Flea3's sensor over an ideal rendered frame. Order as in a camera: motion
// during the exposure, the lens (optical blur, vignetting), then the sensor (gain, shot and read
// noise, 8-bit quantisation).
#include "tamar/scenes/camera_sensor.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>
#include <cstring>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

namespace {

constexpr int kStep = 4;                   ///< the streak field's grid step (px)
constexpr int kBlock = 32, kHalfMax = 21;  ///< streaks are clamped at +-40 px: +-20 each side
constexpr int kChunk = 4;                  ///< blocks that share one table of row integrals

/// Each pixel's streak over the exposure on a coarse grid (blur varies smoothly but for depth
/// edges), enlarged to the image: fx, fy in px, clamped at +-40. `max_px` is the longest.
void streakField(const cv::Mat& depth_m, const Eigen::Isometry3d& T_start_end, const PinholeRadtan& camera, int W,
                 int H, cv::Mat& fx, cv::Mat& fy, double* max_px) {
  // Half the motion each side of mid-exposure (the frame's pose).
  const Eigen::AngleAxisd aa(T_start_end.linear());
  Eigen::Isometry3d Hh = Eigen::Isometry3d::Identity();
  Hh.linear() = Eigen::AngleAxisd(0.5 * aa.angle(), aa.axis()).toRotationMatrix();
  Hh.translation() = 0.5 * T_start_end.translation();
  const Eigen::Isometry3d Hs = Hh, He = Hh.inverse();  // mid-cam point -> start cam, end cam
  const int gw = (W + kStep - 1) / kStep + 1, gh = (H + kStep - 1) / kStep + 1;
  fx.create(gh, gw, CV_32F);
  fy.create(gh, gw, CV_32F);
  const double f_x = camera.fx_px, f_y = camera.fy_px, c_x = camera.cx_px, c_y = camera.cy_px;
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
}

/// A block's longest streak (px) and its largest vertical part, from a sparse sample of it.
void blockMotion(const cv::Mat& flow_x, const cv::Mat& flow_y, const cv::Rect& r, double* longest, float* max_dy) {
  float mx2 = 0.0f;
  *max_dy = 0.0f;
  auto visit = [&](int v, int u) {
    const float fxv = flow_x.at<float>(v, u), fyv = flow_y.at<float>(v, u);
    mx2 = std::max(mx2, fxv * fxv + fyv * fyv);
    *max_dy = std::max(*max_dy, std::abs(fyv));
  };
  for (int v = r.y; v < r.y + r.height; v += kStep / 2)
    for (int u = r.x; u < r.x + r.width; u += kStep / 2) visit(v, u);
  visit(r.y + r.height - 1, r.x + r.width - 1);
  *longest = std::sqrt(static_cast<double>(mx2));
}

/// Running integrals of a chunk of rows for streakAlongRows: per row (the chunk's, and one above
/// and below) and column (the chunk's, kHalfMax + 1 beyond each side, replicated beyond the
/// image), the pixel S and the integral C of the row linearly interpolated (trapezoids), per
/// channel. Built once per kChunk blocks side by side (it was built per block, 2.4x the pixels,
/// before 2026-12-25; a whole row's table no longer stays in the cache). C is a double: over a
/// chunk it grows to ~5e4, where a float's difference of nearby values would lose ~0.01, a
/// fraction of a grey level over the shortest streaks.
struct RowIntegrals {
  int x0 = 0, y0 = 0, ncol = 0;
  std::vector<double> C;   ///< [row][col][ch]
  std::vector<float> S;    ///< [row][col][ch]

  void build(const cv::Mat& bgr, int band_y, int band_h, int chunk_x, int chunk_w) {
    const int W = bgr.cols, H = bgr.rows, nrow = band_h + 2;
    x0 = chunk_x - kHalfMax - 1;
    y0 = band_y - 1;
    ncol = chunk_w + 2 * kHalfMax + 2;
    C.resize(static_cast<std::size_t>(nrow) * ncol * 3);
    S.resize(C.size());
    for (int j = 0; j < nrow; ++j) {
      const std::uint8_t* row = bgr.ptr<std::uint8_t>(std::clamp(y0 + j, 0, H - 1));
      double* c = C.data() + static_cast<std::size_t>(j) * ncol * 3;
      float* sv = S.data() + static_cast<std::size_t>(j) * ncol * 3;
      double acc[3] = {0.0, 0.0, 0.0};
      float prev[3] = {0.0f, 0.0f, 0.0f};
      for (int i = 0; i < ncol; ++i) {
        const std::uint8_t* px = row + 3 * std::clamp(x0 + i, 0, W - 1);
        for (int ch = 0; ch < 3; ++ch) {
          const float v = px[ch];
          if (i > 0) acc[ch] += 0.5 * (prev[ch] + v);
          c[3 * i + ch] = acc[ch];
          sv[3 * i + ch] = v;
          prev[ch] = v;
        }
      }
    }
  }
};

/// Streaks within 1 px of a row: the exact average of the (linearly interpolated) row over the
/// streak, from the row's running integral (O(1) per pixel whatever the streak's length); the
/// vertical part (<= 1 px) as two taps at +-dy/2, interpolated between rows.
void streakAlongRows(const RowIntegrals& ri, const cv::Mat& flow_x, const cv::Mat& flow_y, const cv::Rect& r,
                     cv::Mat& out) {
  const int ncol = ri.ncol;
  const double x_lim = static_cast<double>(ncol - 1) - 1e-3;
  for (int v = r.y; v < r.y + r.height; ++v) {
    const float* px = flow_x.ptr<float>(v);
    const float* py = flow_y.ptr<float>(v);
    std::uint8_t* o = out.ptr<std::uint8_t>(v);
    const std::size_t j0 = static_cast<std::size_t>(v - ri.y0);
    for (int u = r.x; u < r.x + r.width; ++u) {
      // The streak's ends (table columns) and the rows its +-dy/2 taps fall on.
      const double hx = std::max(0.5 * std::abs(px[u]), 0.01), ady = std::abs(py[u]);
      const double xa = std::clamp(u - hx - ri.x0, 0.0, x_lim), xb = std::clamp(u + hx - ri.x0, 0.0, x_lim);
      const int ia = static_cast<int>(xa), ib = static_cast<int>(xb);
      const double fa = xa - ia, fb = xb - ib;
      double sum[3] = {0.0, 0.0, 0.0};
      auto addRow = [&](std::size_t j, double w) {
        const std::size_t ka = (j * ncol + ia) * 3, kb = (j * ncol + ib) * 3;
        for (int ch = 0; ch < 3; ++ch) {
          const double ea = ri.C[ka + ch] + fa * ri.S[ka + ch] + 0.5 * fa * fa * (ri.S[ka + 3 + ch] - ri.S[ka + ch]);
          const double eb = ri.C[kb + ch] + fb * ri.S[kb + ch] + 0.5 * fb * fb * (ri.S[kb + 3 + ch] - ri.S[kb + ch]);
          sum[ch] += w * (eb - ea);
        }
      };
      addRow(j0, 1.0 - 0.5 * ady);
      if (ady > 0.01) {
        addRow(j0 - 1, 0.25 * ady);
        addRow(j0 + 1, 0.25 * ady);
      }
      const double scale = 1.0 / std::max(xb - xa, 1e-3);
      for (int ch = 0; ch < 3; ++ch)
        o[3 * u + ch] = static_cast<std::uint8_t>(std::clamp(sum[ch] * scale + 0.5, 0.0, 255.0));
    }
  }
}

/// Any other motion: the average of n bilinear samples along the motion (uniform in time), n
/// from the block's longest streak (one cv::remap per sample).
void streakBySamples(const cv::Mat& bgr, const cv::Mat& flow_x, const cv::Mat& flow_y, const cv::Rect& r, double longest,
                     cv::Mat& out, cv::Mat& mx, cv::Mat& my, cv::Mat& sample, cv::Mat& acc) {
  const int n = std::clamp(static_cast<int>(std::ceil(longest)) + 1, 2, 24);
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

}  // namespace

cv::Mat CameraSensor::motionBlur(const cv::Mat& bgr, const cv::Mat& depth_m, const Eigen::Isometry3d& T_start_end,
                                 double* max_px) const {
  *max_px = 0.0;
  const int W = bgr.cols, H = bgr.rows;
  cv::Mat fx, fy;
  streakField(depth_m, T_start_end, camera_, W, H, fx, fy, max_px);
  if (*max_px < 0.3) return bgr;
  const int gw = fx.cols, gh = fx.rows;
  cv::Mat flow_x, flow_y;
  cv::resize(fx, flow_x, cv::Size(gw * kStep, gh * kStep), 0, 0, cv::INTER_LINEAR);
  cv::resize(fy, flow_y, cv::Size(gw * kStep, gh * kStep), 0, 0, cv::INTER_LINEAR);
  flow_x = flow_x(cv::Rect(0, 0, W, H));
  flow_y = flow_y(cv::Rect(0, 0, W, H));
  // A box streak per 32 x 32 block, blocks that move < 0.3 px left sharp; along rows when the
  // block's streaks stay within 1 px of a row (the usual case: a side-looking camera moving
  // forwards, or panning), else by samples. bench_render: the first costs about a fifth of the
  // second on the default route.
  cv::Mat out = bgr.clone();
  const int bw = (W + kBlock - 1) / kBlock, bh = (H + kBlock - 1) / kBlock;
  cv::parallel_for_(cv::Range(0, bh), [&](const cv::Range& range) {
    cv::Mat mx, my, sample, acc;
    RowIntegrals integrals;
    for (int band = range.start; band < range.end; ++band) {
      int built = -1;  // the chunk whose integrals are in the table
      for (int bx = 0; bx < bw; ++bx) {
        const cv::Rect r(bx * kBlock, band * kBlock, std::min(kBlock, W - bx * kBlock), std::min(kBlock, H - band * kBlock));
        double longest = 0.0;
        float max_dy = 0.0f;
        blockMotion(flow_x, flow_y, r, &longest, &max_dy);
        if (longest < 0.3) continue;
        if (max_dy <= 1.0f) {
          const int chunk = bx / kChunk, cx = chunk * kChunk * kBlock;
          if (built != chunk) integrals.build(bgr, r.y, r.height, cx, std::min(kChunk * kBlock, W - cx));
          built = chunk;
          streakAlongRows(integrals, flow_x, flow_y, r, out);
        } else {
          streakBySamples(bgr, flow_x, flow_y, r, longest, out, mx, my, sample, acc);
        }
      }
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
    if (vignette_small_.size() != small.size()) cv::resize(vignette_, vignette_small_, small.size(), 0, 0, cv::INTER_AREA);
    grey.convertTo(grey, CV_32F);
    const double mean = std::max(cv::mean(grey.mul(vignette_small_))[0] / 255.0, 1e-3);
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
  // sigma^2 = k level + (k read)^2 with k = 255 G / full well (noiseSigma), the level clipped
  // at white; rounded to 8 bits (half up) and saturated.
  const float k_shot = static_cast<float>(255.0 * gain / o_.full_well_e);
  const float var_read = static_cast<float>(std::pow(255.0 * gain * o_.read_noise_e / o_.full_well_e, 2));
  const float g = static_cast<float>(gain);
  cv::Mat out(H, W, CV_8UC3);
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& r) {
    std::vector<float> gv(3 * static_cast<std::size_t>(W));  // gain x vignetting per value of the row
    for (int v = r.start; v < r.end; ++v) {
      const std::uint8_t* in = img.ptr<std::uint8_t>(v);
      const float* vig = vignette_.ptr<float>(v);
      std::uint8_t* o = out.ptr<std::uint8_t>(v);
      const float* z = normals_.data() + offsets[static_cast<std::size_t>(v)];
      for (int u = 0; u < W; ++u) gv[3 * u] = gv[3 * u + 1] = gv[3 * u + 2] = g * vig[u];
      int i = 0;
#if defined(__SSE2__)
      // Four values at a time, the same float operations as the scalar loop below (same output).
      const __m128 k4 = _mm_set1_ps(k_shot), r4 = _mm_set1_ps(var_read), white = _mm_set1_ps(255.0f),
                   zero = _mm_setzero_ps(), half = _mm_set1_ps(0.5f);
      const __m128i nil = _mm_setzero_si128();
      for (; i + 4 <= 3 * W; i += 4) {
        std::int32_t px4;
        std::memcpy(&px4, in + i, 4);
        const __m128i b = _mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128(px4), nil), nil);
        const __m128 level = _mm_mul_ps(_mm_loadu_ps(gv.data() + i), _mm_cvtepi32_ps(b));
        const __m128 sigma = _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(k4, _mm_min_ps(level, white)), r4));
        const __m128 val = _mm_add_ps(_mm_min_ps(_mm_max_ps(_mm_add_ps(level, _mm_mul_ps(sigma, _mm_loadu_ps(z + i))), zero), white), half);
        const __m128i q = _mm_cvttps_epi32(val);
        const std::int32_t packed = _mm_cvtsi128_si32(_mm_packus_epi16(_mm_packs_epi32(q, nil), nil));
        std::memcpy(o + i, &packed, 4);
      }
#endif
      for (; i < 3 * W; ++i) {
        const float level = gv[static_cast<std::size_t>(i)] * in[i];
        const float sigma = std::sqrt(k_shot * std::min(level, 255.0f) + var_read);
        o[i] = static_cast<std::uint8_t>(std::clamp(level + sigma * z[i], 0.0f, 255.0f) + 0.5f);
      }
    }
  });
  frame.bgr = out;
  cv::cvtColor(frame.bgr, frame.grey, cv::COLOR_BGR2GRAY);
  return rep;
}

}  // namespace tamar::scenes
