// Procedural textures. Noise is OpenCV's: seeded random grids (std::mt19937_64) enlarged by cubic
// interpolation and summed over octaves; patterns (stones, bricks, windows, lettering) are drawn
// with OpenCV's drawing functions. Everything is tileable: random grids repeat with the tile, and
// shapes that cross an edge are drawn again on the other side.
#include "tamar/scenes/textures.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>

namespace tamar::scenes {
namespace {

constexpr double kPi = std::numbers::pi;

/// Tileable smooth noise in [0, 1] of size (w, h) from a cells_x x cells_y random grid.
cv::Mat tileNoise(std::mt19937_64& rng, int w, int h, int cells_x, int cells_y) {
  cv::Mat grid(cells_y, cells_x, CV_32F);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (int y = 0; y < cells_y; ++y)
    for (int x = 0; x < cells_x; ++x) grid.at<float>(y, x) = u(rng);
  cv::Mat tiled, big;
  cv::repeat(grid, 3, 3, tiled);
  cv::resize(tiled, big, cv::Size(3 * w, 3 * h), 0, 0, cv::INTER_CUBIC);
  return big(cv::Rect(w, h, w, h)).clone();
}

/// Fractal sum of octaves, normalised to [0, 1].
cv::Mat fbm(std::mt19937_64& rng, int w, int h, int cells, int octaves, double gain = 0.5, double aspect = 1.0) {
  cv::Mat acc = cv::Mat::zeros(h, w, CV_32F);
  double amp = 1.0, total = 0.0;
  for (int o = 0; o < octaves; ++o) {
    const int cx = std::max(1, cells << o), cy = std::max(1, static_cast<int>(std::lround((cells << o) * aspect)));
    acc += tileNoise(rng, w, h, cx, cy) * amp;
    total += amp;
    amp *= gain;
  }
  acc /= total;
  cv::normalize(acc, acc, 0.0, 1.0, cv::NORM_MINMAX);
  return acc;
}

/// base * (lo + (hi - lo) * noise), per channel.
cv::Mat modulate(const cv::Scalar& bgr, const cv::Mat& noise, double lo, double hi) {
  std::vector<cv::Mat> ch(3);
  for (int c = 0; c < 3; ++c) ch[c] = noise * (bgr[c] * (hi - lo)) + bgr[c] * lo;
  cv::Mat out;
  cv::merge(ch, out);
  out.convertTo(out, CV_8UC3);
  return out;
}

cv::Scalar jitter(const cv::Scalar& c, double amount, std::mt19937_64& rng) {
  // Mostly brightness, a little hue.
  std::uniform_real_distribution<double> u(1.0 - amount, 1.0 + amount), h(0.96, 1.04);
  const double k = u(rng);
  return cv::Scalar(std::clamp(c[0] * k * h(rng), 0.0, 255.0), std::clamp(c[1] * k * h(rng), 0.0, 255.0),
                    std::clamp(c[2] * k * h(rng), 0.0, 255.0));
}

/// Draws a filled ellipse and its copies across the edges, so the texture tiles.
void wrapEllipse(cv::Mat& img, cv::Point2d c, cv::Size2d axes, double angle, const cv::Scalar& col) {
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      cv::ellipse(img, cv::Point(static_cast<int>(c.x + dx * img.cols), static_cast<int>(c.y + dy * img.rows)),
                  cv::Size(std::max(1, static_cast<int>(axes.width)), std::max(1, static_cast<int>(axes.height))), angle,
                  0, 360, col, cv::FILLED, cv::LINE_AA);
}

void wrapRect(cv::Mat& img, cv::Rect r, const cv::Scalar& col, int thickness = cv::FILLED) {
  for (int dx = -1; dx <= 1; ++dx) cv::rectangle(img, r + cv::Point(dx * img.cols, 0), col, thickness, cv::LINE_8);
}

cv::Mat mud(std::mt19937_64& rng) {
  const int n = 256;
  cv::Mat img = modulate(cv::Scalar(58, 78, 96), fbm(rng, n, n, 4, 5), 0.55, 1.25);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 260; ++i) {  // pebbles, shells, wet patches
    const double r = 1.5 + 4.0 * u(rng) * u(rng);
    const cv::Scalar c = u(rng) < 0.5 ? cv::Scalar(40, 52, 62) : cv::Scalar(120, 140, 150);
    wrapEllipse(img, {u(rng) * n, u(rng) * n}, {r, r * (0.5 + 0.5 * u(rng))}, 180 * u(rng), jitter(c, 0.2, rng));
  }
  return img;
}

cv::Mat meadow(std::mt19937_64& rng) {
  const int n = 256;
  cv::Mat img = modulate(cv::Scalar(48, 112, 88), fbm(rng, n, n, 3, 6), 0.45, 1.3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 500; ++i) {  // tussocks and flowers
    const double r = 1.0 + 3.0 * u(rng);
    const double k = u(rng);
    const cv::Scalar c = k < 0.6 ? cv::Scalar(25, 60, 45) : (k < 0.85 ? cv::Scalar(70, 150, 120) : cv::Scalar(170, 210, 225));
    wrapEllipse(img, {u(rng) * n, u(rng) * n}, {r, r * 0.6}, 180 * u(rng), jitter(c, 0.2, rng));
  }
  return img;
}

cv::Mat foliage(std::mt19937_64& rng) {
  const int n = 256;
  cv::Mat img = modulate(cv::Scalar(22, 58, 34), fbm(rng, n, n, 4, 4), 0.5, 1.3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 600; ++i) {  // leaf clusters: dark shadow under, lit top
    const cv::Point2d c(u(rng) * n, u(rng) * n);
    const double r = 2.0 + 5.0 * u(rng);
    const double a = 180 * u(rng);
    wrapEllipse(img, c + cv::Point2d(2.0, 2.5), {r, r * 0.7}, a, cv::Scalar(6, 18, 10));
    const cv::Scalar lit = jitter(u(rng) < 0.7 ? cv::Scalar(45, 125, 70) : cv::Scalar(70, 165, 140), 0.3, rng);
    wrapEllipse(img, c, {r * 0.85, r * 0.6}, a, lit);
  }
  return img;
}

cv::Mat bark(std::mt19937_64& rng) {
  const int n = 256;
  cv::Mat img = modulate(cv::Scalar(60, 72, 82), fbm(rng, n, n, 6, 4, 0.55, 0.12), 0.45, 1.35);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 70; ++i) {  // cracks
    double x = u(rng) * n, y = u(rng) * n;
    const double len = 20 + 60 * u(rng);
    std::vector<cv::Point> pts;
    for (double t = 0; t < len; t += 4) pts.emplace_back(static_cast<int>(x + 2.0 * (u(rng) - 0.5)), static_cast<int>(y + t));
    for (int dy = -1; dy <= 1; ++dy) {
      std::vector<cv::Point> p2 = pts;
      for (auto& p : p2) p.y += dy * n;
      cv::polylines(img, p2, false, cv::Scalar(18, 22, 26), 1 + static_cast<int>(2 * u(rng)), cv::LINE_AA);
    }
  }
  return img;
}

cv::Mat stone(std::mt19937_64& rng) {
  // 512 px = 3 m of rubble granite: courses 0.25-0.7 m high (summing to the tile), blocks
  // 0.3-1.1 m long with jittered corners, grey speckled stone in dark mortar. Tileable.
  const int n = 512;
  cv::Mat img(n, n, CV_8UC3, cv::Scalar(44, 47, 50));  // mortar
  const cv::Mat grain = fbm(rng, n, n, 8, 4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const cv::Scalar base = jitter(cv::Scalar(128, 134, 138), 0.08, rng);
  std::vector<double> heights;
  double total = 0.0;
  while (total < n) heights.push_back(n * (0.08 + 0.15 * u(rng))), total += heights.back();
  for (auto& h : heights) h *= n / total;
  double y = 0.0;
  for (const double h : heights) {
    double x = u(rng) * n;
    const double x_end = x + n;
    while (x < x_end - 1) {
      const double w = std::min(x_end - x, n * (0.1 + 0.27 * u(rng)));
      auto j = [&](double v) { return v + (u(rng) - 0.5) * 0.18 * std::min(w, h); };
      std::vector<cv::Point> poly = {{static_cast<int>(j(x + 2)), static_cast<int>(j(y + 2))},
                                     {static_cast<int>(j(x + w - 2)), static_cast<int>(j(y + 2))},
                                     {static_cast<int>(j(x + w - 2)), static_cast<int>(j(y + h - 2))},
                                     {static_cast<int>(j(x + 2)), static_cast<int>(j(y + h - 2))}};
      const cv::Scalar c = jitter(base, 0.25, rng);
      for (int dx : {-n, 0, n}) {  // wrap horizontally
        std::vector<cv::Point> q = poly;
        for (auto& p : q) p.x += dx;
        cv::fillConvexPoly(img, q, c, cv::LINE_AA);
      }
      x += w;
    }
    y += h;
  }
  cv::Mat speckle(n, n, CV_8UC1);
  {  // seeded from the texture's own generator (never cv::theRNG)
    cv::RNG r(rng());
    r.fill(speckle, cv::RNG::UNIFORM, 0, 255);
  }
  cv::Mat sp;
  speckle.convertTo(sp, CV_32F, 0.35 / 255.0, 0.82);
  cv::Mat g3, s3;
  cv::cvtColor(grain, g3, cv::COLOR_GRAY2BGR);
  cv::cvtColor(sp, s3, cv::COLOR_GRAY2BGR);
  cv::Mat f;
  img.convertTo(f, CV_32FC3);
  f = f.mul(g3 * 0.6 + cv::Scalar::all(0.7)).mul(s3);  // all three channels
  f.convertTo(img, CV_8UC3);
  return img;
}

/// A foliage texture recoloured for another species (BGR gains).
cv::Mat tinted(cv::Mat img, const cv::Scalar& gains) {
  cv::Mat f;
  img.convertTo(f, CV_32FC3);
  cv::multiply(f, gains, f);
  f.convertTo(img, CV_8UC3);
  return img;
}

cv::Mat brick(std::mt19937_64& rng) {
  // 512 px = 6 m: two storeys of 3 m, two windows each.
  const int n = 512;
  const double ppm = n / 6.0;
  cv::Mat img(n, n, CV_8UC3, cv::Scalar(150, 165, 175));  // mortar
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const cv::Scalar base = u(rng) < 0.7 ? jitter(cv::Scalar(50, 70, 150), 0.12, rng) : jitter(cv::Scalar(120, 150, 175), 0.1, rng);
  const double bh = 0.075 * ppm, bw = 0.225 * ppm;
  const int rows = static_cast<int>(std::round(n / bh));
  const double bh2 = static_cast<double>(n) / rows;
  const int cols = static_cast<int>(std::round(n / bw));
  const double bw2 = static_cast<double>(n) / cols;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double x = c * bw2 + (r % 2) * bw2 / 2;
      wrapRect(img, cv::Rect(static_cast<int>(x) + 1, static_cast<int>(r * bh2) + 1, static_cast<int>(bw2) - 1,
                             static_cast<int>(bh2) - 1),
               jitter(base, 0.15, rng));
    }
  const cv::Scalar frame(235, 240, 240), glass = jitter(cv::Scalar(70, 55, 40), 0.3, rng);
  for (int storey = 0; storey < 2; ++storey)
    for (int k = 0; k < 2; ++k) {
      const int wx = static_cast<int>((0.9 + 3.0 * k) * ppm), wy = static_cast<int>((0.7 + 3.0 * storey) * ppm);
      const int ww = static_cast<int>(1.2 * ppm), wh = static_cast<int>(1.5 * ppm);
      cv::rectangle(img, cv::Rect(wx - 6, wy - 6, ww + 12, wh + 12), frame, cv::FILLED);
      cv::rectangle(img, cv::Rect(wx, wy, ww, wh), glass, cv::FILLED);
      cv::line(img, {wx + ww / 2, wy}, {wx + ww / 2, wy + wh}, frame, 4);
      cv::line(img, {wx, wy + wh / 2}, {wx + ww, wy + wh / 2}, frame, 4);
      if (u(rng) < 0.5) cv::rectangle(img, cv::Rect(wx + 2, wy + 2, ww / 2 - 4, wh / 2 - 4), cv::Scalar(150, 140, 130), cv::FILLED);
    }
  return img;
}

cv::Mat roof(std::mt19937_64& rng) {
  const int n = 256;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const cv::Scalar base = u(rng) < 0.5 ? cv::Scalar(45, 60, 120) : cv::Scalar(80, 78, 75);
  cv::Mat img(n, n, CV_8UC3, cv::Scalar(25, 25, 25));
  const int rows = 12, cols = 10;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const int x = c * n / cols + (r % 2) * n / cols / 2;
      wrapRect(img, cv::Rect(x + 1, r * n / rows + 1, n / cols - 2, n / rows - 3), jitter(base, 0.2, rng));
    }
  return img;
}

cv::Mat hull(std::mt19937_64& rng) {
  // Four bands, one boat livery each: colour, sheer stripe, boot-top, registration and name.
  const int n = 512, bh = n / 4;
  cv::Mat img(n, n, CV_8UC3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const cv::Scalar colours[] = {{235, 235, 235}, {90, 40, 20}, {40, 40, 170}, {60, 110, 40}, {200, 210, 215}, {30, 30, 30}};
  const char* names[] = {"MARY ANN", "TAMAR", "PENDRAGON", "SEA HARE", "KESTREL", "BLUEBELL", "ST PIRAN", "CURLEW"};
  const char* ports[] = {"FY", "PZ", "PH", "SS", "TO", "DH"};
  for (int b = 0; b < 4; ++b) {
    const int top = (3 - b) * bh;  // band b is v in [b/4, (b+1)/4]: row 0 is the top of the image
    const cv::Scalar body = jitter(colours[static_cast<int>(u(rng) * 6) % 6], 0.05, rng);
    cv::rectangle(img, cv::Rect(0, top, n, bh), body, cv::FILLED);
    const bool dark = body[0] + body[1] + body[2] < 300;
    const cv::Scalar ink = dark ? cv::Scalar(240, 240, 240) : cv::Scalar(20, 20, 20);
    cv::rectangle(img, cv::Rect(0, top + bh - 22, n, 22), cv::Scalar(25, 25, 30), cv::FILLED);            // boot-top
    cv::rectangle(img, cv::Rect(0, top + 8, n, 9), jitter(cv::Scalar(30, 160, 200), 0.4, rng), cv::FILLED);  // sheer stripe
    const std::string reg = std::string(ports[static_cast<int>(u(rng) * 6) % 6]) + " " + std::to_string(10 + static_cast<int>(u(rng) * 890));
    const std::string name = names[static_cast<int>(u(rng) * 8) % 8];
    cv::putText(img, reg, {20, top + 72}, cv::FONT_HERSHEY_SIMPLEX, 1.6, ink, 4, cv::LINE_AA);
    cv::putText(img, name, {270, top + 66}, cv::FONT_HERSHEY_DUPLEX, 0.9, ink, 2, cv::LINE_AA);
    for (int k = 0; k < 4; ++k) cv::circle(img, {200 + 60 * k, top + 35}, 7, cv::Scalar(60, 50, 40), cv::FILLED);
    // rust streaks and fenders
    for (int k = 0; k < 6; ++k) {
      const int x = static_cast<int>(u(rng) * n);
      cv::line(img, {x, top + 20}, {x + 2, top + bh - 24}, cv::Scalar(40, 70, 110), 1 + static_cast<int>(2 * u(rng)), cv::LINE_AA);
    }
    for (int k = 0; k < 3; ++k) {
      const int x = 60 + static_cast<int>(u(rng) * (n - 120));
      cv::rectangle(img, cv::Rect(x, top + 30, 14, 40), cv::Scalar(20, 20, 20), cv::FILLED);
    }
  }
  return img;
}

cv::Mat cabin(std::mt19937_64& rng) {
  const int n = 128;
  cv::Mat img = modulate(cv::Scalar(210, 220, 225), fbm(rng, n, n, 4, 3), 0.8, 1.1);
  cv::rectangle(img, cv::Rect(10, 30, 46, 40), cv::Scalar(50, 40, 30), cv::FILLED);
  cv::rectangle(img, cv::Rect(72, 30, 46, 40), cv::Scalar(50, 40, 30), cv::FILLED);
  cv::line(img, {0, 100}, {n, 100}, cv::Scalar(60, 60, 60), 3);
  return img;
}

cv::Mat reeds(std::mt19937_64& rng) {
  // 256 px = 2.5 m; stems from the bottom (row n-1) up to varied heights, seed heads on top.
  const int n = 256;
  cv::Mat img = modulate(cv::Scalar(40, 65, 70), fbm(rng, n, n, 8, 2, 0.5, 0.2), 0.5, 1.1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 420; ++i) {
    const double x = u(rng) * n;
    const double h = n * (0.45 + 0.55 * u(rng));
    const double lean = 10.0 * (u(rng) - 0.5);
    const double k = u(rng);
    const cv::Scalar c = k < 0.5 ? cv::Scalar(80, 150, 170) : (k < 0.8 ? cv::Scalar(50, 120, 105) : cv::Scalar(30, 60, 70));
    for (int dx = -1; dx <= 1; ++dx) {
      const cv::Point a(static_cast<int>(x) + dx * n, n - 1), b(static_cast<int>(x + lean) + dx * n, static_cast<int>(n - h));
      cv::line(img, a, b, jitter(c, 0.2, rng), 1 + static_cast<int>(2 * u(rng)), cv::LINE_AA);
      if (u(rng) < 0.3) cv::ellipse(img, b, cv::Size(2, 7), 90 + lean, 0, 360, cv::Scalar(40, 70, 100), cv::FILLED);
    }
  }
  return img;
}

cv::Mat hills(std::mt19937_64& rng) {
  // 512 px = 160 m: woods, fields and hedges seen from afar.
  const int n = 512;
  cv::Mat img = modulate(cv::Scalar(40, 85, 62), fbm(rng, n, n, 3, 6), 0.45, 1.3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 22; ++i) {  // fields with hedgerows
    const cv::Rect r(static_cast<int>(u(rng) * n), static_cast<int>(u(rng) * n), 40 + static_cast<int>(110 * u(rng)),
                     30 + static_cast<int>(90 * u(rng)));
    const double k = u(rng);
    const cv::Scalar c = k < 0.4 ? cv::Scalar(60, 140, 120) : (k < 0.7 ? cv::Scalar(70, 120, 150) : cv::Scalar(45, 100, 70));
    wrapRect(img, r, jitter(c, 0.15, rng));
    wrapRect(img, r, cv::Scalar(20, 45, 28), 3);
  }
  for (int i = 0; i < 700; ++i) {  // tree clumps
    const double r = 2.0 + 5.0 * u(rng);
    wrapEllipse(img, {u(rng) * n, u(rng) * n}, {r, r}, 0, jitter(cv::Scalar(22, 55, 32), 0.25, rng));
  }
  for (int i = 0; i < 12; ++i) {  // farm buildings
    const cv::Rect r(static_cast<int>(u(rng) * n), static_cast<int>(u(rng) * n), 6 + static_cast<int>(8 * u(rng)), 5 + static_cast<int>(6 * u(rng)));
    wrapRect(img, r, u(rng) < 0.5 ? cv::Scalar(200, 205, 210) : cv::Scalar(60, 70, 120));
  }
  return img;
}

}  // namespace

cv::Mat makeTexture(Material m, std::uint64_t seed) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(m) * 7919u + 17u);
  switch (m) {
    case Material::kMud: return mud(rng);
    case Material::kMeadow: return meadow(rng);
    case Material::kFoliage: return foliage(rng);
    case Material::kConifer: return tinted(foliage(rng), cv::Scalar(0.95, 0.72, 0.55));
    case Material::kFoliageLight: return tinted(foliage(rng), cv::Scalar(0.7, 1.2, 1.25));
    case Material::kBark: return bark(rng);
    case Material::kStone: return stone(rng);
    case Material::kBrick: return brick(rng);
    case Material::kRoof: return roof(rng);
    case Material::kHull: return hull(rng);
    case Material::kCabin: return cabin(rng);
    case Material::kReeds: return reeds(rng);
    case Material::kHills: return hills(rng);
    case Material::kTestWhite: return cv::Mat(8, 8, CV_8UC3, cv::Scalar(255, 255, 255));
    case Material::kTestBlack: return cv::Mat(8, 8, CV_8UC3, cv::Scalar(0, 0, 0));
    case Material::kTestChecker: {
      cv::Mat img(64, 64, CV_8UC3, cv::Scalar(0, 0, 0));
      for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
          if (((x / 32) + (y / 32)) % 2 == 0) img.at<cv::Vec3b>(y, x) = {255, 255, 255};
      return img;
    }
  }
  return cv::Mat(8, 8, CV_8UC3, cv::Scalar(255, 0, 255));
}

Eigen::Vector3d sunDirection(const SceneOptions& o) {
  const double el = o.sun_elevation_deg * kPi / 180.0, az = o.sun_azimuth_deg * kPi / 180.0;
  return {std::cos(el) * std::sin(az), std::cos(el) * std::cos(az), std::sin(el)};
}

Eigen::Vector2d skyDirectionToPixel(const Eigen::Vector3d& d, int w, int h) {
  const Eigen::Vector3d n = d.normalized();
  const double u = 0.5 * std::atan2(n.x(), n.y()) / kPi + 0.5;
  const double v = std::atan2(n.z(), std::hypot(n.x(), n.y())) / kPi + 0.5;
  return {u * w - 0.5, (1.0 - v) * h - 0.5};
}

cv::Mat makeSkyPanorama(const SceneOptions& o, std::uint64_t seed, int w) {
  const int h = w / 2;
  std::mt19937_64 rng(seed * 0xD1B54A32D192ED03ull + 99u);
  // Clouds: fbm, wider than tall near the horizon; periodic in azimuth (columns).
  const cv::Mat clouds = fbm(rng, w, h, 8, 6, 0.55, 0.5);
  const cv::Mat detail = fbm(rng, w, h, 24, 3, 0.5, 0.5);
  const Eigen::Vector3d sun = sunDirection(o);
  cv::Mat img(h, w, CV_8UC3);
  const Eigen::Vector3d zenith(200, 125, 70), horizon(225, 212, 196), haze(210, 205, 200);  // BGR
  const double cover = o.cloud_cover;
  for (int r = 0; r < h; ++r) {
    const double v = 1.0 - (r + 0.5) / h;
    const double el = (v - 0.5) * kPi;
    for (int c = 0; c < w; ++c) {
      const double az = ((c + 0.5) / w - 0.5) * 2.0 * kPi;
      const Eigen::Vector3d d(std::cos(el) * std::sin(az), std::cos(el) * std::cos(az), std::sin(el));
      Eigen::Vector3d col;
      if (el < 0.0) {
        col = haze * (0.85 + 0.15 * std::exp(el * 8.0));
      } else {
        const double t = std::pow(std::sin(el), 0.45);
        col = horizon * (1 - t) + zenith * t;
        // Clouds: threshold by cover, denser and flatter toward the horizon.
        const double n = 0.75 * clouds.at<float>(r, c) + 0.25 * detail.at<float>(r, c);
        // Cloud layers seen at low elevation are foreshortened: more cover toward the horizon.
        const double thr = 1.0 - cover - 0.25 * std::exp(-el * 5.0);
        double a = std::clamp((n - thr) / 0.18, 0.0, 1.0) * std::clamp(el / 0.03, 0.0, 1.0);
        const double shade = 0.72 + 0.35 * std::clamp(n - thr, 0.0, 0.5) * 2.0 * (1.0 - 0.5 * detail.at<float>(r, c));
        const Eigen::Vector3d cloud = Eigen::Vector3d(235, 235, 238) * std::min(shade, 1.05);
        col = col * (1 - a) + cloud * a;
        // Horizon haze band.
        col = col * (1.0 - std::exp(-el * 12.0) * 0.6) + haze * std::exp(-el * 12.0) * 0.6;
      }
      const double cos_sun = d.dot(sun);
      const double glow = std::pow(std::max(0.0, cos_sun), 60.0) * 0.45 + (cos_sun > 0.99985 ? 2.0 : 0.0);
      col += Eigen::Vector3d(230, 250, 255) * glow;
      img.at<cv::Vec3b>(r, c) = cv::Vec3b(cv::saturate_cast<uchar>(col[0]), cv::saturate_cast<uchar>(col[1]),
                                          cv::saturate_cast<uchar>(col[2]));
    }
  }
  return img;
}

Eigen::Vector3f sampleSky(const cv::Mat& pano, const Eigen::Vector3d& dir) {
  const Eigen::Vector2d p = skyDirectionToPixel(dir, pano.cols, pano.rows);
  const int x0 = static_cast<int>(std::floor(p.x())), y0 = static_cast<int>(std::floor(p.y()));
  const float fx = static_cast<float>(p.x() - x0), fy = static_cast<float>(p.y() - y0);
  auto px = [&](int x, int y) {
    x = ((x % pano.cols) + pano.cols) % pano.cols;
    y = std::clamp(y, 0, pano.rows - 1);
    const cv::Vec3b v = pano.at<cv::Vec3b>(y, x);
    return Eigen::Vector3f(v[0], v[1], v[2]);
  };
  const Eigen::Vector3f a = px(x0, y0) * (1 - fx) + px(x0 + 1, y0) * fx;
  const Eigen::Vector3f b = px(x0, y0 + 1) * (1 - fx) + px(x0 + 1, y0 + 1) * fx;
  return (a * (1 - fy) + b * fy) / 255.0f;
}

}  // namespace tamar::scenes
