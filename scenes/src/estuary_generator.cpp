// The seeded procedural estuary: a channel along the route whose banks bend, with mud flats, reed
// edges, quays, moored boats, buildings, wooded valley sides and, beyond their rims, a plateau
// rising to uplands 3.5-5 km away.
//
// Geometry is laid out in route coordinates: s (arc length along the route) and the lateral
// distance from the waterline, e (metres, positive inland). Each bank is a grid of stations x
// columns (the near strip, 3 m stations, 400 m deep) and a coarse far strip out to the hills; small
// objects are placed on the grid. Smooth randomness is sums of sinusoids with seeded phases (no
// noise library is packaged for Debian that we would want for this; the sums are a few lines).
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <stdexcept>

#include "tamar/scenes/estuary.hpp"

namespace tamar::scenes {

std::string toString(Material m) {
  static const char* names[kMaterialCount] = {"mud",  "meadow", "foliage", "bark",  "stone",
                                              "brick", "roof",  "hull",    "cabin", "reeds",
                                              "hills", "test_white", "test_checker", "test_black",
                                              "conifer", "foliage_light"};
  return names[static_cast<int>(m)];
}

void Mesh::append(const Mesh& o) {
  const auto base = static_cast<std::uint32_t>(vertices_m.size());
  vertices_m.insert(vertices_m.end(), o.vertices_m.begin(), o.vertices_m.end());
  normals.insert(normals.end(), o.normals.begin(), o.normals.end());
  uv.insert(uv.end(), o.uv.begin(), o.uv.end());
  for (const auto& t : o.triangles) triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

Eigen::AlignedBox3f Mesh::bounds() const {
  Eigen::AlignedBox3f b;
  for (const auto& v : vertices_m) b.extend(v);
  return b;
}

std::size_t Estuary::triangleCount() const {
  std::size_t n = 0;
  for (const auto& m : meshes) n += m.triangles.size();
  return n;
}

std::vector<Eigen::Vector2d> defaultRoute() {
  std::vector<Eigen::Vector2d> r;
  for (int i = 0; i <= 16; ++i) {
    const double x = 50.0 * i;
    r.emplace_back(x, 40.0 * std::sin(x / 800.0 * std::numbers::pi));
  }
  return r;
}

Mesh makeQuad(const std::array<Eigen::Vector3d, 4>& c, Material material) {
  Mesh m;
  m.material = material;
  const Eigen::Vector3d n = (c[1] - c[0]).cross(c[3] - c[0]).normalized();
  const Eigen::Vector2f uv[4] = {{0.f, 0.f}, {1.f, 0.f}, {1.f, 1.f}, {0.f, 1.f}};
  for (int i = 0; i < 4; ++i) {
    m.vertices_m.push_back(c[i].cast<float>());
    m.normals.push_back(n.cast<float>());
    m.uv.push_back(uv[i]);
  }
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

Mesh makeBox(const Eigen::Vector3d& centre, const Eigen::Vector3d& size, double yaw, Material material,
             double uv_scale_m) {
  Mesh m;
  m.material = material;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d h = size / 2.0;
  // Six faces: normal axis, sign; corners counter-clockwise seen from outside.
  for (int axis = 0; axis < 3; ++axis) {
    for (int sgn : {-1, 1}) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = sgn;
      std::array<Eigen::Vector3d, 4> c;
      const double ua[4] = {-1, 1, 1, -1}, vb[4] = {-1, -1, 1, 1};
      for (int i = 0; i < 4; ++i) {
        Eigen::Vector3d p;
        p[axis] = sgn * h[axis];
        p[a] = ua[i] * h[a] * sgn;
        p[b] = vb[i] * h[b];
        c[i] = p;
      }
      const auto base = static_cast<std::uint32_t>(m.vertices_m.size());
      for (int i = 0; i < 4; ++i) {
        m.vertices_m.push_back((centre + R * c[i]).cast<float>());
        m.normals.push_back((R * n).cast<float>());
        // Horizontal faces map (x, y); vertical faces map (along, z) so textures stand upright.
        const double u = axis == 2 ? c[i][0] : c[i][a == 2 ? b : a];
        const double v = axis == 2 ? c[i][1] : c[i][2];
        m.uv.emplace_back(static_cast<float>((u + h[axis == 2 ? 0 : (a == 2 ? b : a)]) / uv_scale_m),
                          static_cast<float>((v + h[axis == 2 ? 1 : 2]) / uv_scale_m));
      }
      m.triangles.push_back({base, base + 1, base + 2});
      m.triangles.push_back({base, base + 2, base + 3});
    }
  }
  return m;
}

namespace {

constexpr double kPi = std::numbers::pi;

double smoothstep(double a, double b, double x) {
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

/// Smooth 1-D randomness in [0, 1]: three sinusoids with seeded phases around a wavelength.
struct Noise1 {
  double wl[3], ph[3], amp[3];
  Noise1(std::mt19937_64& rng, double wavelength) {
    std::uniform_real_distribution<double> u(0.0, 2.0 * kPi);
    const double f[3] = {1.0, 0.43, 2.7};
    const double a[3] = {1.0, 0.6, 0.35};
    for (int i = 0; i < 3; ++i) {
      wl[i] = wavelength * f[i];
      ph[i] = u(rng);
      amp[i] = a[i];
    }
  }
  double operator()(double s) const {
    double v = 0.0, n = 0.0;
    for (int i = 0; i < 3; ++i) {
      v += amp[i] * std::sin(2.0 * kPi * s / wl[i] + ph[i]);
      n += amp[i];
    }
    return 0.5 + 0.5 * v / n;
  }
};

/// Smooth 2-D randomness: sum of plane sinusoids with seeded directions and phases.
/// ridged = true gives sharp crests (1 - |sin|)^2, as ridge lines on a horizon.
struct Noise2 {
  struct C {
    double kx, ky, ph, a;
  };
  std::vector<C> comps;
  bool ridged;
  Noise2(std::mt19937_64& rng, double wl_min, double wl_max, int n, bool ridged_) : ridged(ridged_) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < n; ++i) {
      const double wl = wl_min * std::pow(wl_max / wl_min, u(rng));
      const double dir = 2.0 * kPi * u(rng);
      comps.push_back({2.0 * kPi / wl * std::cos(dir), 2.0 * kPi / wl * std::sin(dir), 2.0 * kPi * u(rng),
                       wl / wl_max});
    }
  }
  double operator()(double x, double y) const {
    double v = 0.0, n = 0.0;
    for (const auto& c : comps) {
      const double s = std::sin(c.kx * x + c.ky * y + c.ph);
      v += c.a * (ridged ? (1.0 - std::abs(s)) * (1.0 - std::abs(s)) : 0.5 + 0.5 * s);
      n += c.a;
    }
    return v / n;  // [0, 1]
  }
};

struct Station {
  Eigen::Vector2d c;  ///< point on the (extended) route
  Eigen::Vector2d n;  ///< unit normal to port (left of travel)
  double s;           ///< arc length from the route start (negative before it)
};

/// Stations every ds along the route extended straight by `margin` at both ends. The normal is
/// the tangent averaged over +-smooth_m (keeps offset curves from folding on bends).
std::vector<Station> makeStations(const std::vector<Eigen::Vector2d>& route, double ds, double margin,
                                  double smooth_m) {
  std::vector<double> cum{0.0};
  for (std::size_t i = 1; i < route.size(); ++i) cum.push_back(cum.back() + (route[i] - route[i - 1]).norm());
  const double L = cum.back();
  const Eigen::Vector2d t0 = (route[1] - route[0]).normalized();
  const Eigen::Vector2d t1 = (route.back() - route[route.size() - 2]).normalized();
  auto at = [&](double s) -> Eigen::Vector2d {
    if (s <= 0.0) return route.front() + t0 * s;
    if (s >= L) return route.back() + t1 * (s - L);
    const auto it = std::upper_bound(cum.begin(), cum.end(), s);
    const std::size_t i = static_cast<std::size_t>(it - cum.begin());
    const double seg = cum[i] - cum[i - 1];
    const double f = seg > 0 ? (s - cum[i - 1]) / seg : 0.0;
    return route[i - 1] + f * (route[i] - route[i - 1]);
  };
  std::vector<Station> out;
  const int n = static_cast<int>(std::ceil((L + 2 * margin) / ds));
  for (int i = 0; i <= n; ++i) {
    const double s = -margin + (L + 2 * margin) * i / n;
    const double h = std::max(smooth_m, 1.0);
    const Eigen::Vector2d t = (at(s + h) - at(s - h)).normalized();
    out.push_back({at(s), Eigen::Vector2d(-t.y(), t.x()), s});
  }
  return out;
}

/// Appends one quad (four corners, counter-clockwise from above/outside) with given per-corner
/// normals and uvs to a mesh.
void addQuad(Mesh& m, const Eigen::Vector3d* p, const Eigen::Vector3d* n, const Eigen::Vector2d* uv) {
  const auto base = static_cast<std::uint32_t>(m.vertices_m.size());
  for (int i = 0; i < 4; ++i) {
    m.vertices_m.push_back(p[i].cast<float>());
    m.normals.push_back(n[i].cast<float>());
    m.uv.push_back(uv[i].cast<float>());
  }
  m.triangles.push_back({base, base + 1, base + 2});
  m.triangles.push_back({base, base + 2, base + 3});
}

/// A pitched roof (two slopes) over a yawed rectangle, gables included.
Mesh makeRoof(const Eigen::Vector3d& base_centre, double length, double width, double rise, double yaw) {
  Mesh m;
  m.material = Material::kRoof;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double hl = length / 2 + 0.4, hw = width / 2 + 0.4;
  auto P = [&](double x, double y, double z) -> Eigen::Vector3d { return base_centre + R * Eigen::Vector3d(x, y, z); };
  const Eigen::Vector3d a0 = P(-hl, -hw, 0), a1 = P(hl, -hw, 0), r0 = P(-hl, 0, rise), r1 = P(hl, 0, rise);
  const Eigen::Vector3d b0 = P(-hl, hw, 0), b1 = P(hl, hw, 0);
  const double slope_len = std::hypot(hw, rise);
  {
    const Eigen::Vector3d p[4] = {a0, a1, r1, r0};
    const Eigen::Vector3d nn = (a1 - a0).cross(r0 - a0).normalized();
    const Eigen::Vector3d n[4] = {nn, nn, nn, nn};
    const Eigen::Vector2d uv[4] = {{0, 0}, {length / 3, 0}, {length / 3, slope_len / 3}, {0, slope_len / 3}};
    addQuad(m, p, n, uv);
  }
  {
    const Eigen::Vector3d p[4] = {b1, b0, r0, r1};
    const Eigen::Vector3d nn = (b0 - b1).cross(r1 - b1).normalized();
    const Eigen::Vector3d n[4] = {nn, nn, nn, nn};
    const Eigen::Vector2d uv[4] = {{0, 0}, {length / 3, 0}, {length / 3, slope_len / 3}, {0, slope_len / 3}};
    addQuad(m, p, n, uv);
  }
  return m;
}

/// A tree: hexagonal trunk (bark) and a faceted crown (foliage).
void addTree(Mesh& bark, Mesh& foliage, const Eigen::Vector3d& base, double height, double crown_r,
             double rot, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.85, 1.15);
  const int k = 6;
  const double trunk_r = std::max(0.12, 0.035 * height);
  const double trunk_top = 0.45 * height;
  for (int i = 0; i < k; ++i) {
    const double a0 = rot + 2 * kPi * i / k, a1 = rot + 2 * kPi * (i + 1) / k;
    const Eigen::Vector3d d0(std::cos(a0), std::sin(a0), 0), d1(std::cos(a1), std::sin(a1), 0);
    const Eigen::Vector3d p[4] = {base + trunk_r * d0 - Eigen::Vector3d(0, 0, 0.5), base + trunk_r * d1 - Eigen::Vector3d(0, 0, 0.5),
                                  base + 0.7 * trunk_r * d1 + Eigen::Vector3d(0, 0, trunk_top),
                                  base + 0.7 * trunk_r * d0 + Eigen::Vector3d(0, 0, trunk_top)};
    const Eigen::Vector3d n[4] = {d0, d1, d1, d0};
    const double uu0 = static_cast<double>(i) / k, uu1 = static_cast<double>(i + 1) / k;
    const Eigen::Vector2d uv[4] = {{uu0, 0}, {uu1, 0}, {uu1, trunk_top / 2}, {uu0, trunk_top / 2}};
    addQuad(bark, p, n, uv);
  }
  // Crown: rings (height fraction, radius fraction), jittered, apex on top, bottom cap.
  const double rings[4][2] = {{0.3, 0.45}, {0.5, 1.0}, {0.72, 0.85}, {0.9, 0.4}};
  std::vector<std::vector<Eigen::Vector3d>> ring_pts(4);
  for (int r = 0; r < 4; ++r)
    for (int i = 0; i < k; ++i) {
      const double a = rot + 2 * kPi * (i + 0.5 * (r % 2)) / k;
      const double rr = crown_r * rings[r][1] * u(rng);
      ring_pts[r].push_back(base + Eigen::Vector3d(rr * std::cos(a), rr * std::sin(a), height * rings[r][0] * u(rng)));
    }
  const Eigen::Vector3d centre = base + Eigen::Vector3d(0, 0, 0.6 * height);
  const Eigen::Vector3d apex = base + Eigen::Vector3d(0, 0, height);
  auto nrm = [&](const Eigen::Vector3d& p) { return (p - centre).normalized(); };
  const double uvs = 3.0;  // metres per texture repeat on the crown
  auto uvOf = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d d = p - centre;
    return Eigen::Vector2d((std::atan2(d.y(), d.x()) + kPi) * crown_r / uvs, d.z() / uvs);
  };
  for (int r = 0; r + 1 < 4; ++r)
    for (int i = 0; i < k; ++i) {
      const int j = (i + 1) % k;
      const Eigen::Vector3d p[4] = {ring_pts[r][i], ring_pts[r][j], ring_pts[r + 1][j], ring_pts[r + 1][i]};
      const Eigen::Vector3d n[4] = {nrm(p[0]), nrm(p[1]), nrm(p[2]), nrm(p[3])};
      const Eigen::Vector2d uv[4] = {uvOf(p[0]), uvOf(p[0]) + Eigen::Vector2d((p[1] - p[0]).norm() / uvs, 0),
                                     uvOf(p[0]) + Eigen::Vector2d((p[2] - p[3]).norm() / uvs, (p[2] - p[1]).norm() / uvs),
                                     uvOf(p[0]) + Eigen::Vector2d(0, (p[3] - p[0]).norm() / uvs)};
      addQuad(foliage, p, n, uv);
    }
  for (int i = 0; i < k; ++i) {  // top cone and bottom cap as degenerate quads (triangles)
    const int j = (i + 1) % k;
    const Eigen::Vector3d p[4] = {ring_pts[3][i], ring_pts[3][j], apex, apex};
    const Eigen::Vector3d n[4] = {nrm(p[0]), nrm(p[1]), Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ()};
    const Eigen::Vector2d uv[4] = {{0, 0}, {1, 0}, {0.5, 0.8}, {0.5, 0.8}};
    addQuad(foliage, p, n, uv);
    const Eigen::Vector3d q[4] = {ring_pts[0][j], ring_pts[0][i], centre - Eigen::Vector3d(0, 0, 0.3 * height),
                                  centre - Eigen::Vector3d(0, 0, 0.3 * height)};
    const Eigen::Vector3d m[4] = {nrm(q[0]), nrm(q[1]), -Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
    addQuad(foliage, q, m, uv);
  }
}

/// A moored boat: hull (lettered texture band `band` of 4) with a pointed bow, and a cabin.
void addBoat(Mesh& hull, Mesh& cabin, const Eigen::Vector3d& centre, double length, double beam, double yaw,
             int band, std::mt19937_64& rng) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double hl = length / 2, hb = beam / 2;
  const double z0 = -0.5, z1 = 0.6 + 0.12 * length;  // keel below water, deck above
  // Deck outline (counter-clockwise from above): stern corners, shoulders, bow point.
  const std::vector<Eigen::Vector2d> outline = {{-hl, -hb}, {0.4 * hl, -hb}, {hl, 0}, {0.4 * hl, hb}, {-hl, hb}};
  const double v0 = band / 4.0, v1 = (band + 1) / 4.0;
  double along = 0.0;
  const double perim = [&] {
    double p = 0;
    for (std::size_t i = 0; i < outline.size(); ++i) p += (outline[(i + 1) % outline.size()] - outline[i]).norm();
    return p;
  }();
  for (std::size_t i = 0; i < outline.size(); ++i) {
    const Eigen::Vector2d a = outline[i], b = outline[(i + 1) % outline.size()];
    const double len = (b - a).norm();
    const Eigen::Vector2d d = (b - a) / len;
    const Eigen::Vector3d nn = R * Eigen::Vector3d(d.y(), -d.x(), 0);
    const double keel_in = 0.75;  // the keel outline is narrower
    const Eigen::Vector3d p[4] = {centre + R * Eigen::Vector3d(a.x(), a.y() * keel_in, z0),
                                  centre + R * Eigen::Vector3d(b.x(), b.y() * keel_in, z0),
                                  centre + R * Eigen::Vector3d(b.x(), b.y(), z1),
                                  centre + R * Eigen::Vector3d(a.x(), a.y(), z1)};
    const Eigen::Vector3d n[4] = {nn, nn, nn, nn};
    const double u0 = 2.0 * along / perim, u1 = 2.0 * (along + len) / perim;  // each side spans ~one texture
    const Eigen::Vector2d uv[4] = {{u0, v0}, {u1, v0}, {u1, v1}, {u0, v1}};
    addQuad(hull, p, n, uv);
    along += len;
  }
  // Deck as a fan of the outline (cabin material: planking).
  {
    const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d c0 = centre + R * Eigen::Vector3d(outline[0].x(), outline[0].y(), z1);
    for (std::size_t i = 1; i + 1 < outline.size(); ++i) {
      const Eigen::Vector3d p[4] = {c0, centre + R * Eigen::Vector3d(outline[i].x(), outline[i].y(), z1),
                                    centre + R * Eigen::Vector3d(outline[i + 1].x(), outline[i + 1].y(), z1),
                                    centre + R * Eigen::Vector3d(outline[i + 1].x(), outline[i + 1].y(), z1)};
      const Eigen::Vector3d n[4] = {up, up, up, up};
      const Eigen::Vector2d uv[4] = {{outline[0].x() / 2, outline[0].y() / 2},
                                     {outline[i].x() / 2, outline[i].y() / 2},
                                     {outline[i + 1].x() / 2, outline[i + 1].y() / 2},
                                     {outline[i + 1].x() / 2, outline[i + 1].y() / 2}};
      addQuad(cabin, p, n, uv);
    }
  }
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double cl = length * (0.25 + 0.2 * u(rng)), cb = beam * 0.7, ch = 1.2 + 0.8 * u(rng);
  const double cx = -hl * 0.2 + (u(rng) - 0.5) * length * 0.2;
  cabin.append(makeBox(centre + R * Eigen::Vector3d(cx, 0, z1 + ch / 2), {cl, cb, ch}, yaw, Material::kCabin, 1.5));
}

/// Where a landmark stands: the bank point at (arc length s, metres inland e) with its inland
/// normal, the ground height there, and the mesh of a material.
struct LandmarkSite {
  std::function<std::pair<Eigen::Vector2d, Eigen::Vector2d>(double, double)> point;
  std::function<double(double, double)> ground;
  std::function<Mesh&(Material)> mesh;
  int sign = 1;  ///< +1 port bank
};

/// A yawed box whose base sits at ground level at (s, e), `along` x `across` x `height`.
void landmarkBox(const LandmarkSite& site, double s, double e, double along, double across, double height,
                 Material m, double base_z = std::numeric_limits<double>::quiet_NaN()) {
  const auto [xy, n] = site.point(s, e);
  const double z0 = std::isnan(base_z) ? site.ground(s, e) - 1.0 : base_z;
  const double yaw = std::atan2(n.y(), n.x()) + kPi / 2;
  site.mesh(m).append(makeBox({xy.x(), xy.y(), z0 + height / 2}, {along, across, height}, yaw, m, 3.0));
}

/// The route's landmark (SceneOptions::landmark) on the port bank at arc length s0.
void addLandmark(const std::string& kind, double s0, const LandmarkSite& site, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  if (kind == "viaduct") {
    // Calstock's railway viaduct (12 granite arches, ~36 m): piers and a deck across the valley
    // side, facing the river (the real one crosses the river itself). Straight, as a viaduct is:
    // piers, spandrels and deck on one line along the bank's direction at s0, each pier standing
    // on the ground under it (the bank bends away from the line, so a pier stands on its own
    // (s, e), found by one projection onto the bank's local normal). Piers that followed the
    // bend under a straight deck stood off it at the ends, skewed and apparently afloat.
    const auto [p0, n0] = site.point(s0, 30.0);
    const Eigen::Vector2d t0(-n0.y(), n0.x());
    const double sgn = (site.point(s0 + 1.0, 30.0).first - p0).dot(t0) >= 0.0 ? 1.0 : -1.0;  // t0 along +s
    const double yaw = std::atan2(n0.y(), n0.x()) + kPi / 2;
    const double deck_z = site.ground(s0, 30.0) + 36.0;
    auto groundUnder = [&](double ds) {  // ground height under the line's point ds along it
      const Eigen::Vector2d q = p0 + sgn * ds * t0;
      const auto [pb, nb] = site.point(s0 + ds, 30.0);
      return site.ground(s0 + ds, 30.0 + (q - pb).dot(nb));
    };
    auto box = [&](double ds, double along, double across, double height, double z0) {
      const Eigen::Vector2d q = p0 + sgn * ds * t0;
      site.mesh(Material::kStone).append(
          makeBox({q.x(), q.y(), z0 + height / 2}, {along, across, height}, yaw, Material::kStone, 3.0));
    };
    for (int i = 0; i < 12; ++i) {
      const double ds = -110.0 + 20.0 * i;
      const double g = groundUnder(ds) - 2.0;
      box(ds, 3.2, 6.0, deck_z - g, g);              // pier
      box(ds + 10.0, 17.0, 6.0, 4.5, deck_z - 5.0);  // arch spandrel
    }
    box(0.0, 244.0, 7.0, 2.0, deck_z);               // deck
  } else if (kind == "cotehele_quay") {
    // Cotehele Quay: a row of granite quay buildings and warehouses, the museum's barge alongside.
    for (int i = 0; i < 6; ++i) {
      const double s = s0 - 40.0 + 15.0 * i, h = 5.0 + 3.0 * U(rng);
      landmarkBox(site, s, 12.0, 13.0, 8.0, h, Material::kStone);
      const auto [xy, n] = site.point(s, 12.0);
      site.mesh(Material::kRoof).append(
          makeRoof({xy.x(), xy.y(), site.ground(s, 12.0) - 1.0 + h}, 13.0, 8.0, 3.2, std::atan2(n.y(), n.x()) + kPi / 2));
    }
    landmarkBox(site, s0 + 5.0, -4.0, 20.0, 5.0, 2.2, Material::kHull, -0.5);
  } else if (kind == "lime_kilns") {
    // Halton Quay's lime kilns: squat granite towers with dark draw-arches, by the quay.
    for (int i = 0; i < 3; ++i) {
      const double s = s0 + 14.0 * i;
      landmarkBox(site, s, 8.0, 10.0, 10.0, 7.5, Material::kStone);
      landmarkBox(site, s, 2.9, 2.2, 0.3, 2.4, Material::kRoof, site.ground(s, 8.0) - 0.2);  // draw arch
    }
  }
  // wooded_bends is a density, handled where trees are placed.
}

enum class BankKind { kNatural, kQuay };

struct BankSection {
  double s0, s1;
  BankKind kind;
  bool reeds;
  double bank_height_m;
  double woods;  ///< tree density factor
};

constexpr double kTileM = 120.0;
constexpr double kNearDs = 3.0;
constexpr double kFarDs = 50.0;
constexpr int kFarTileBase = 100000;  ///< tiles of the far strip (buildFarStrip) are numbered from here
constexpr double kNearDepthM = 400.0;
constexpr int kCols = 17;  ///< columns of the near strip's grid, from the water inland

/// The route with repeated waypoints dropped (zero-length segments have no direction); throws
/// std::invalid_argument when it is too short, not finite or too long to build.
std::vector<Eigen::Vector2d> checkedRoute(const std::vector<Eigen::Vector2d>& route, const SceneOptions& o) {
  if (route.size() < 2) throw std::invalid_argument("EstuaryGenerator: the route needs at least 2 waypoints");
  for (const auto& p : route)
    if (!p.allFinite()) throw std::invalid_argument("EstuaryGenerator: route waypoint is not finite");
  if ((route.back() - route.front()).norm() < 10.0 && route.size() < 3)
    throw std::invalid_argument("EstuaryGenerator: the route must span at least 10 m");
  std::vector<Eigen::Vector2d> r{route.front()};
  for (const auto& p : route)
    if ((p - r.back()).norm() > 1e-3) r.push_back(p);
  if (r.size() < 2) throw std::invalid_argument("EstuaryGenerator: the route has no length");
  double length_m = 2.0 * o.route_margin_m;
  for (std::size_t i = 1; i < r.size(); ++i) length_m += (r[i] - r[i - 1]).norm();
  if (!(length_m <= EstuaryGenerator::kMaxChannelLengthM))
    throw std::invalid_argument("EstuaryGenerator: the channel (route plus 2 x route_margin_m) is " +
                                std::to_string(length_m / 1000.0) + " km long; at most " +
                                std::to_string(EstuaryGenerator::kMaxChannelLengthM / 1000.0) + " km is built");
  return r;
}

/// What every placer shares: the options, the one random stream (drawn in a fixed order: the
/// output depends on it), the land's noise fields and the meshes keyed by (tile, material,
/// detail), merged at the end.
struct World {
  const SceneOptions& o;
  std::mt19937_64& rng;
  std::uniform_real_distribution<double> U{0.0, 1.0};
  const Noise2 rolling, ridges, ridge_detail, valley;
  std::map<std::tuple<int, int, bool>, Mesh> acc;
  std::vector<Station> near_st;

  World(const SceneOptions& options, std::mt19937_64& random, const std::vector<Eigen::Vector2d>& r)
      : o(options),
        rng(random),
        rolling(rng, 90.0, 400.0, 6, false),
        ridges(rng, 900.0, 4000.0, 4, true),
        ridge_detail(rng, 150.0, 500.0, 5, true),
        valley(rng, 700.0, 2500.0, 4, false),
        near_st(makeStations(r, kNearDs, o.route_margin_m, 30.0)) {}

  Mesh& meshFor(int tile, Material m, bool detail) {
    Mesh& mesh = acc[{tile, static_cast<int>(m), detail}];
    mesh.material = m;
    mesh.detail = detail;
    return mesh;
  }

  /// Land height at lateral distance e from the waterline (inland), distance d from the route.
  double landZ(double e, double d, double x, double y, double mud_w, double bank_h) const {
    double z = 0.25 + bank_h * smoothstep(mud_w, mud_w + 18.0, e);
    z += 7.0 * rolling(x, y) * smoothstep(mud_w + 15.0, mud_w + 160.0, e);
    // The valley side: rising valley_height_min..max over the first few hundred metres.
    z += (o.valley_height_min_m + (o.valley_height_max_m - o.valley_height_min_m) * valley(x, y)) *
         smoothstep(mud_w + 12.0, mud_w + 900.0, e);
    // Beyond the rims, the plateau rising inland to the uplands: hill_height_max_m t^p, t = 0 at
    // hill_distance_min_m, 1 at upland_distance_m. With p >= 1 the height grows faster than the
    // distance d, so the elevation angle z / d seen from the river grows with d up to the uplands,
    // which stand above the nearer rims and make the skyline at most azimuths. (The old ridges, at
    // most 1.8 x higher at 5 km than at 1.4 km, were lower in angle than the first crest, which
    // hid them.) Past t = 1 the rise rounds over (same slope at t = 1, at most 0.25 more): no
    // mesa edge. Broad domes (the rolling noise at 8 x its scale: 0.7-3.2 km) vary the uplands by
    // +-20 %; combes are cut where the ridged noise peaks, on narrow lines, so the plateau between
    // them stays broad; spurs roughen the top by +-5 %.
    const double t = (d - o.hill_distance_min_m) / (o.upland_distance_m - o.hill_distance_min_m);
    const double p = o.upland_exponent;
    const double rise = t <= 0.0   ? 0.0
                        : t <= 1.0 ? std::pow(t, p)
                                   : 1.0 + 0.25 * (1.0 - std::exp(-4.0 * p * (t - 1.0)));
    const double dome = rolling(0.125 * x, 0.125 * y);
    const double combe = smoothstep(0.15, 0.45, ridges(x, y)), spur = ridge_detail(x, y);
    z += o.hill_height_max_m * rise * (0.8 + 0.4 * dome) * (1.0 - o.hill_dissection * combe) *
         (0.95 + 0.1 * spur);
    return z;
  }

  /// The tile of the near strip at arc length s on a side.
  int nearTile(double s, int side_i) const {
    return static_cast<int>(std::floor((s + o.route_margin_m) / kTileM)) * 2 + side_i;
  }
};

/// One bank (port or starboard): its waterline's distance from the route, mud flats, sections of
/// quay or natural bank, and the ground along it. Its noises are drawn when it is made.
struct Bank {
  World& w;
  int side_i;
  int sign;  ///< +1 port, -1 starboard
  double bmin, bmax;
  Waterline* waterline;
  const Noise1 bank_noise, mud_noise, wood_noise;
  std::vector<BankSection> sections;

  Bank(World& world, int side_index, int side_sign, double bank_min, double bank_max, Waterline* line)
      : w(world),
        side_i(side_index),
        sign(side_sign),
        bmin(bank_min),
        bmax(bank_max),
        waterline(line),
        bank_noise(w.rng, w.o.bank_wavelength_m),
        mud_noise(w.rng, 0.6 * w.o.bank_wavelength_m),
        wood_noise(w.rng, 1.5 * w.o.bank_wavelength_m) {}

  double bank(double s) const { return bmin + (bmax - bmin) * bank_noise(s); }
  double mudWidth(double s) const {
    return std::max(0.4, w.o.mud_flat_max_m * std::clamp(1.6 * mud_noise(s) - 0.35, 0.0, 1.0));
  }
  const BankSection& sectionAt(double s) const {
    for (const auto& b : sections)
      if (s < b.s1) return b;
    return sections.back();
  }
  double sLo() const { return w.near_st.front().s; }
  double sHi() const { return w.near_st.back().s; }

  /// The point e metres inland of the waterline at arc length s, and the route's normal there.
  std::pair<Eigen::Vector2d, Eigen::Vector2d> pointAt(double s, double e_from_waterline) const {
    const auto& near_st = w.near_st;
    const std::size_t ns = near_st.size();
    const double f = (s - near_st.front().s) / (near_st.back().s - near_st.front().s) * (ns - 1);
    const std::size_t i = std::min(static_cast<std::size_t>(std::max(0.0, f)), ns - 2);
    const double t = std::clamp(f - static_cast<double>(i), 0.0, 1.0);
    const Eigen::Vector2d c = (1 - t) * near_st[i].c + t * near_st[i + 1].c;
    const Eigen::Vector2d n = ((1 - t) * near_st[i].n + t * near_st[i + 1].n).normalized();
    return {c + sign * n * (bank(s) + e_from_waterline), n};
  }
  double groundZ(double s, double e) const {
    const BankSection& sec = sectionAt(s);
    const auto [xy, n] = pointAt(s, e);
    const double b = bank(s);
    if (sec.kind == BankKind::kQuay)
      return e <= 12.0 ? sec.bank_height_m : w.landZ(e, b + e, xy.x(), xy.y(), 6.0, 0.0) - 0.25 + sec.bank_height_m;
    return w.landZ(e, b + e, xy.x(), xy.y(), mudWidth(s), sec.bank_height_m);
  }
};

/// Sections of bank along s: quay or natural, with their own character.
void planSections(Bank& bank) {
  World& w = bank.w;
  for (double s = w.near_st.front().s; s < w.near_st.back().s + 1.0;) {
    const double len = 40.0 + 160.0 * w.U(w.rng);
    BankSection b;
    b.s0 = s;
    b.s1 = s + len;
    b.kind = w.U(w.rng) < w.o.quay_fraction ? BankKind::kQuay : BankKind::kNatural;
    b.reeds = w.U(w.rng) < w.o.reeds_fraction;
    b.bank_height_m = b.kind == BankKind::kQuay ? 1.8 + 0.6 * w.U(w.rng) : 1.5 + 4.0 * w.U(w.rng);
    b.woods = 0.3 + 1.4 * bank.wood_noise(s) * w.U(w.rng) + 0.3;
    bank.sections.push_back(b);
    s += len;
  }
}

/// The near strip: a grid of stations x kCols columns from the water inland.
struct NearGrid {
  std::vector<Eigen::Vector3d> P, N;  ///< corners and their smoothed normals
  std::vector<double> E;              ///< each corner's distance inland of the waterline
  std::vector<BankKind> kind;         ///< per station
  std::vector<double> mudw;           ///< per station
};

/// The grid's corners (and the waterline) from each station's section profile.
NearGrid layNearGrid(Bank& bank) {
  const World& w = bank.w;
  const std::size_t ns = w.near_st.size();
  NearGrid g;
  g.P.resize(ns * kCols);
  g.E.resize(ns * kCols);
  g.kind.resize(ns);
  g.mudw.resize(ns);
  for (std::size_t i = 0; i < ns; ++i) {
    const Station& st = w.near_st[i];
    const BankSection& sec = bank.sectionAt(st.s);
    g.kind[i] = sec.kind;
    const double b = bank.bank(st.s);
    const double mw = bank.mudWidth(st.s);
    g.mudw[i] = mw;
    double e[kCols];
    double z[kCols];
    if (sec.kind == BankKind::kNatural) {
      const double base[kCols] = {-8, -3, 0, 0.5 * mw, mw, mw + 3, mw + 8, mw + 15, mw + 25, 40, 60, 90, 130, 180, 250, 320, kNearDepthM};
      std::copy(base, base + kCols, e);
    } else {
      const double base[kCols] = {-8, -3, -0.1, 0, 4, 8, 12, 18, 25, 40, 60, 90, 130, 180, 250, 320, kNearDepthM};
      std::copy(base, base + kCols, e);
    }
    for (int j = 5; j < kCols; ++j) e[j] = std::max(e[j], e[j - 1] + 2.0);
    for (int j = 0; j < kCols; ++j) {
      const Eigen::Vector2d xy = st.c + bank.sign * st.n * (b + e[j]);
      if (sec.kind == BankKind::kNatural) {
        if (e[j] <= 0.0) z[j] = -0.35 + 0.12 * e[j];
        else if (j <= 4) z[j] = -0.35 + 0.6 * e[j] / mw;
        else z[j] = w.landZ(e[j], b + e[j], xy.x(), xy.y(), mw, sec.bank_height_m);
      } else {
        if (j <= 2) z[j] = -1.6;
        else if (j <= 6) z[j] = sec.bank_height_m;
        else z[j] = w.landZ(e[j], b + e[j], xy.x(), xy.y(), 6.0, 0.0) - 0.25 + sec.bank_height_m;
      }
      g.P[i * kCols + j] = Eigen::Vector3d(xy.x(), xy.y(), z[j]);
      g.E[i * kCols + j] = e[j];
    }
    bank.waterline->points_m.push_back(st.c + bank.sign * st.n * b);
  }
  return g;
}

/// Smooth normals from grid neighbours.
void smoothNearNormals(NearGrid& g, int sign) {
  const std::size_t ns = g.kind.size();
  g.N.resize(ns * kCols);
  for (std::size_t i = 0; i < ns; ++i)
    for (int j = 0; j < kCols; ++j) {
      const Eigen::Vector3d ds = g.P[std::min(i + 1, ns - 1) * kCols + j] - g.P[(i > 0 ? i - 1 : 0) * kCols + j];
      const Eigen::Vector3d de = g.P[i * kCols + std::min(j + 1, kCols - 1)] - g.P[i * kCols + std::max(j - 1, 0)];
      Eigen::Vector3d n = (sign > 0 ? ds.cross(de) : de.cross(ds));
      if (n.z() < 0) n = -n;
      g.N[i * kCols + j] = n.norm() > 1e-9 ? n.normalized() : Eigen::Vector3d::UnitZ();
    }
}

/// The grid's quads: mud, meadow, quay stone, and fields above the wooded slope.
void meshNearGrid(World& w, const NearGrid& g, const Bank& bank) {
  const std::size_t ns = g.kind.size();
  for (std::size_t i = 0; i + 1 < ns; ++i) {
    const int tile = w.nearTile(w.near_st[i].s, bank.side_i);
    for (int j = 0; j + 1 < kCols; ++j) {
      Material m;
      double scale;
      if (g.kind[i] == BankKind::kNatural) {
        m = j < 4 ? Material::kMud : Material::kMeadow;
        scale = j < 4 ? 5.0 : 9.0;
      } else {
        m = j < 2 ? Material::kMud : (j < 6 ? Material::kStone : Material::kMeadow);
        scale = j < 6 ? 3.0 : 9.0;
      }
      if (g.E[i * kCols + j] >= 180.0) {  // fields and hedgerows above the wooded slope
        m = Material::kHills;
        scale = 160.0;
      }
      const std::size_t a = i * kCols + j, b = (i + 1) * kCols + j;
      // Corners counter-clockwise seen from above: depends on the side (normal to port or not).
      std::array<std::size_t, 4> idx = bank.sign > 0 ? std::array<std::size_t, 4>{a, b, b + 1, a + 1}
                                                     : std::array<std::size_t, 4>{a, a + 1, b + 1, b};
      Eigen::Vector3d p[4], n[4];
      Eigen::Vector2d uv[4];
      for (int k = 0; k < 4; ++k) {
        p[k] = g.P[idx[k]];
        n[k] = g.N[idx[k]];
        const std::size_t st_i = idx[k] / kCols;
        uv[k] = Eigen::Vector2d(w.near_st[st_i].s / scale, (g.E[idx[k]] + p[k].z()) / scale);
      }
      addQuad(w.meshFor(tile, m, false), p, n, uv);
    }
  }
}

/// A quay wall between stations s0 and s1, and its coping.
void placeQuayWall(World& w, const Bank& bank, int tile, const Station& s0, const Station& s1, const BankSection& sec) {
  const int sign = bank.sign;
  const double b0 = bank.bank(s0.s), b1 = bank.bank(s1.s);
  const double top = sec.bank_height_m + 0.15;
  const Eigen::Vector2d q0 = s0.c + sign * s0.n * (b0 - 0.15), q1 = s1.c + sign * s1.n * (b1 - 0.15);
  const Eigen::Vector3d nn(-sign * s0.n.x(), -sign * s0.n.y(), 0.0);
  Eigen::Vector3d p[4] = {{q0.x(), q0.y(), -1.6}, {q1.x(), q1.y(), -1.6}, {q1.x(), q1.y(), top}, {q0.x(), q0.y(), top}};
  if (sign < 0) std::swap(p[0], p[1]), std::swap(p[2], p[3]);
  const Eigen::Vector3d n[4] = {nn, nn, nn, nn};
  const double u0 = (sign > 0 ? s0.s : s1.s) / 3.0, u1 = (sign > 0 ? s1.s : s0.s) / 3.0;
  const Eigen::Vector2d uv[4] = {{u0, -1.6 / 3}, {u1, -1.6 / 3}, {u1, top / 3}, {u0, top / 3}};
  addQuad(w.meshFor(tile, Material::kStone, false), p, n, uv);
  // Coping on top of the wall.
  const Eigen::Vector2d c0 = s0.c + sign * s0.n * (b0 + 0.6), c1 = s1.c + sign * s1.n * (b1 + 0.6);
  Eigen::Vector3d pc[4] = {{q0.x(), q0.y(), top}, {q1.x(), q1.y(), top}, {c1.x(), c1.y(), top}, {c0.x(), c0.y(), top}};
  if (sign < 0) std::swap(pc[0], pc[1]), std::swap(pc[2], pc[3]);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d nu[4] = {up, up, up, up};
  const Eigen::Vector2d uvc[4] = {{u0, 0}, {u1, 0}, {u1, 0.25}, {u0, 0.25}};
  addQuad(w.meshFor(tile, Material::kStone, false), pc, nu, uvc);
}

/// Two rows of reeds at the mud's edge between stations i and i + 1.
void placeReeds(World& w, const Bank& bank, const NearGrid& g, int tile, std::size_t i) {
  const int sign = bank.sign;
  const Station &s0 = w.near_st[i], &s1 = w.near_st[i + 1];
  const double b0 = bank.bank(s0.s), b1 = bank.bank(s1.s);
  for (double off : {-1.0, -0.2}) {
    const double e0 = g.mudw[i] + off, e1 = g.mudw[i + 1] + off;
    const Eigen::Vector2d q0 = s0.c + sign * s0.n * (b0 + e0), q1 = s1.c + sign * s1.n * (b1 + e1);
    const double h0 = 1.2 + 1.2 * w.U(w.rng), h1 = 1.2 + 1.2 * w.U(w.rng);
    const Eigen::Vector3d nn(-sign * s0.n.x(), -sign * s0.n.y(), 0.3);
    Eigen::Vector3d p[4] = {{q0.x(), q0.y(), -0.3}, {q1.x(), q1.y(), -0.3}, {q1.x(), q1.y(), h1}, {q0.x(), q0.y(), h0}};
    if (sign < 0) std::swap(p[0], p[1]), std::swap(p[2], p[3]);
    const Eigen::Vector3d n[4] = {nn.normalized(), nn.normalized(), nn.normalized(), nn.normalized()};
    const double u0 = s0.s / 2.5, u1 = s1.s / 2.5;
    const Eigen::Vector2d uv[4] = {{u0, 0}, {u1, 0}, {u1, h1 / 2.5}, {u0, h0 / 2.5}};
    addQuad(w.meshFor(tile, Material::kReeds, true), p, n, uv);
  }
}

/// Quay walls along quay sections, reeds along the natural ones that have them.
void placeWallsAndReeds(World& w, const Bank& bank, const NearGrid& g) {
  const std::size_t ns = w.near_st.size();
  for (std::size_t i = 0; i + 1 < ns; ++i) {
    const int tile = w.nearTile(w.near_st[i].s, bank.side_i);
    const BankSection& sec = bank.sectionAt(w.near_st[i].s);
    if (g.kind[i] == BankKind::kQuay) placeQuayWall(w, bank, tile, w.near_st[i], w.near_st[i + 1], sec);
    else if (sec.reeds) placeReeds(w, bank, g, tile, i);
  }
}

using Footprints = std::vector<std::pair<Eigen::Vector2d, double>>;

/// Buildings: stone (granite) and rendered cottages of one or two storeys along quays, a few
/// scattered on natural banks. Returns their footprints so that no tree grows inside.
Footprints placeBuildings(World& w, const Bank& bank, int tile, double t0, double t1) {
  const SceneOptions& o = w.o;
  Footprints footprints;
  const int n_bld = static_cast<int>(std::ceil(o.buildings_per_km * (t1 - t0) / 1000.0 * 1.6));
  for (int k = 0; k < n_bld; ++k) {
    const double s = t0 + (t1 - t0) * w.U(w.rng);
    const BankSection& sec = bank.sectionAt(s);
    const double ue = w.U(w.rng), ul = w.U(w.rng), uw = w.U(w.rng), uh = w.U(w.rng), ukeep = w.U(w.rng), um = w.U(w.rng);
    if (ukeep > (sec.kind == BankKind::kQuay ? 1.0 : 0.2)) continue;
    const double depth = 5.5 + 3.5 * uw, len = 7.0 + 8.0 * ul, height = uh < 0.5 ? 3.2 + 1.3 * uh : 5.5 + 1.0 * uh;
    const double e = (sec.kind == BankKind::kQuay ? 9.0 : bank.mudWidth(s) + 25.0) + depth / 2 + 25.0 * ue;
    const auto [xy, n] = bank.pointAt(s, e);
    const double yaw = std::atan2(n.y(), n.x()) + kPi / 2;
    const double z0 = bank.groundZ(s, e) - 1.0;
    const Material wall = um < 0.65 ? Material::kStone : Material::kBrick;
    w.meshFor(tile, wall, false)
        .append(makeBox({xy.x(), xy.y(), z0 + (height + 1.0) / 2}, {len, depth, height + 1.0}, yaw, wall,
                        wall == Material::kStone ? 3.0 : 6.0));
    w.meshFor(tile, Material::kRoof, false)
        .append(makeRoof({xy.x(), xy.y(), z0 + height + 1.0}, len, depth, (0.35 + 0.2 * um) * depth, yaw));
    footprints.emplace_back(xy, 0.5 * std::hypot(len, depth) + 1.0);
  }
  return footprints;
}

/// Trees: denser near the water, thinned by the section's woods factor; three kinds (broadleaf,
/// conifer, light-leaved), each with its own sizes and colour. None inside a building.
void placeTrees(World& w, const Bank& bank, int tile, double t0, double t1, const Footprints& footprints) {
  const SceneOptions& o = w.o;
  const int n_trees = static_cast<int>(o.trees_per_km * (t1 - t0) / 1000.0 * 1.5);
  for (int k = 0; k < n_trees; ++k) {
    const double s = t0 + (t1 - t0) * w.U(w.rng);
    const BankSection& sec = bank.sectionAt(s);
    const bool wooded_bend = o.landmark == "wooded_bends" && bank.sign > 0 && std::abs(s - o.landmark_s_m) < 250.0;
    const double keep = wooded_bend ? 1.0 : sec.kind == BankKind::kQuay ? 0.15 : sec.woods / 1.5;
    const double ue = w.U(w.rng), uh = w.U(w.rng), ur = w.U(w.rng), uk = w.U(w.rng), usp = w.U(w.rng);
    if (uk > keep) continue;
    const double e_min = sec.kind == BankKind::kQuay ? 35.0 : bank.mudWidth(s) + 4.0;
    const double e = e_min + 220.0 * ue * ue;
    const auto [xy, n] = bank.pointAt(s, e);
    Material crown = Material::kFoliage;
    double h = 6.0 + 14.0 * uh, r = h * (0.25 + 0.15 * ur);
    if (usp < 0.25) crown = Material::kConifer, h = 9.0 + 14.0 * uh, r = h * (0.13 + 0.06 * ur);
    else if (usp < 0.45) crown = Material::kFoliageLight, h = 3.5 + 8.0 * uh, r = h * (0.35 + 0.2 * ur);
    bool inside = false;
    for (const auto& [c, rad] : footprints) inside = inside || (c - xy).norm() < rad + r;
    if (inside) continue;
    addTree(w.meshFor(tile, Material::kBark, true), w.meshFor(tile, crown, true),
            Eigen::Vector3d(xy.x(), xy.y(), bank.groundZ(s, e)), h, r, 2 * kPi * ur, w.rng);
  }
}

/// Moored boats: alongside quays, or off the natural bank at their moorings.
void placeBoats(World& w, const Bank& bank, int tile, double t0, double t1) {
  const int n_boats = static_cast<int>(std::ceil(w.o.boats_per_km * (t1 - t0) / 1000.0));
  for (int k = 0; k < n_boats; ++k) {
    const double s = t0 + (t1 - t0) * w.U(w.rng);
    const BankSection& sec = bank.sectionAt(s);
    const double ul = w.U(w.rng), ub = w.U(w.rng), uo = w.U(w.rng), uf = w.U(w.rng);
    const int band = static_cast<int>(w.U(w.rng) * 4.0) % 4;
    const double len = 5.0 + 9.0 * ul, beam = 1.8 + 0.25 * len * (0.5 + 0.5 * ub);
    // In the water: e < 0. Alongside a quay the hull touches the wall.
    const double e = sec.kind == BankKind::kQuay ? -0.3 - beam / 2 : -2.0 - beam / 2 - 6.0 * uo;
    if (bank.bank(s) + e < beam + 1.0) continue;  // no room in the channel
    const auto [xy, n] = bank.pointAt(s, e);
    const double yaw = std::atan2(n.y(), n.x()) + kPi / 2 + (uf < 0.5 ? 0.0 : kPi);
    addBoat(w.meshFor(tile, Material::kHull, true), w.meshFor(tile, Material::kCabin, true), {xy.x(), xy.y(), 0.0}, len,
            beam, yaw, band, w.rng);
  }
}

/// The objects on the bank, tile by tile: buildings, then trees around them, then boats.
void placeObjects(World& w, const Bank& bank) {
  const double s_lo = bank.sLo(), s_hi = bank.sHi();
  for (double t0 = s_lo; t0 < s_hi; t0 += kTileM) {
    const int tile = static_cast<int>(std::floor((t0 + 1e-6 - s_lo) / kTileM)) * 2 + bank.side_i;
    const double t1 = std::min(t0 + kTileM, s_hi);
    const Footprints footprints = placeBuildings(w, bank, tile, t0, t1);
    placeTrees(w, bank, tile, t0, t1, footprints);
    placeBoats(w, bank, tile, t0, t1);
  }
}

/// The scene's landmark, on the port bank.
void placeLandmark(World& w, const Bank& bank) {
  if (!(bank.sign > 0 && w.o.landmark != "none")) return;
  const double s_lo = bank.sLo(), s_hi = bank.sHi();
  const double s0 = std::clamp(w.o.landmark_s_m, s_lo, s_hi);
  const int tile = static_cast<int>(std::floor((s0 - s_lo) / kTileM)) * 2 + bank.side_i;
  LandmarkSite site{[&](double s, double e) { return bank.pointAt(s, e); }, [&](double s, double e) { return bank.groundZ(s, e); },
                    [&](Material m) -> Mesh& { return w.meshFor(tile, m, false); }, bank.sign};
  addLandmark(w.o.landmark, s0, site, w.rng);
}

/// The far strip: out to the ridges, coarse, with a smoothed normal.
void buildFarStrip(World& w, const Bank& bank, const std::vector<Eigen::Vector2d>& r) {
  const SceneOptions& o = w.o;
  const int sign = bank.sign;
  const double s_lo = bank.sLo(), s_hi = bank.sHi();
  const double far_margin = o.hill_distance_max_m;
  const auto far_st = makeStations(r, kFarDs, far_margin, 1500.0);
  // The same stations with the near strip's normal: the far strip starts exactly on the near
  // strip's outer edge and turns to its own (smoother) normal beyond, so it neither gaps nor folds.
  const auto far_st_near_n = makeStations(r, kFarDs, far_margin, 30.0);
  const std::size_t nf = far_st.size();
  // Rings every 400 m beyond 1.2 km: the plateau's rise and its combes, seen from the river above
  // the rims, are the skyline (coarser rings drew them as large flat facets, mesas and walls).
  const double offs[] = {0,    60,   150,  300,  500,  800,  1200, 1600, 2000,
                         2400, 2800, 3200, 3600, 4000, 4400, 4800, 5800};
  std::vector<std::vector<Eigen::Vector3d>> FP(nf);
  std::vector<std::vector<double>> FD(nf);
  for (std::size_t i = 0; i < nf; ++i) {
    const double b = bank.bank(std::clamp(far_st[i].s, s_lo, s_hi));
    const double d0 = b + kNearDepthM - 30.0;
    for (double off : offs) {
      double d = d0 + off;
      const bool last = d >= o.hill_distance_max_m;
      if (last) d = std::max(o.hill_distance_max_m, d0 + 100.0);
      const Eigen::Vector2d xy = far_st[i].c + sign * (far_st_near_n[i].n * d0 + far_st[i].n * (d - d0));
      double z = w.landZ(d - b, d, xy.x(), xy.y(), 0.0, 4.0);
      if (off == 0.0) z -= 2.0;  // tucked under the near strip's edge
      FP[i].emplace_back(xy.x(), xy.y(), z);
      FD[i].push_back(d);
      if (last) break;
    }
  }
  for (std::size_t i = 0; i + 1 < nf; ++i) {
    const int tile = kFarTileBase + static_cast<int>(std::floor((far_st[i].s + far_margin) / 1000.0)) * 2 + bank.side_i;
    const std::size_t nc = std::min(FP[i].size(), FP[i + 1].size());
    for (std::size_t j = 0; j + 1 < nc; ++j) {
      std::array<Eigen::Vector3d, 4> p = sign > 0
                                             ? std::array<Eigen::Vector3d, 4>{FP[i][j], FP[i + 1][j], FP[i + 1][j + 1], FP[i][j + 1]}
                                             : std::array<Eigen::Vector3d, 4>{FP[i][j], FP[i][j + 1], FP[i + 1][j + 1], FP[i + 1][j]};
      Eigen::Vector3d nn = (p[1] - p[0]).cross(p[3] - p[0]);
      if (nn.z() < 0) nn = -nn;
      nn.normalize();
      const Eigen::Vector3d n[4] = {nn, nn, nn, nn};
      Eigen::Vector2d uv[4];
      for (int k = 0; k < 4; ++k) uv[k] = Eigen::Vector2d(p[k].x() / 160.0, p[k].y() / 160.0);
      addQuad(w.meshFor(tile, Material::kHills, false), p.data(), n, uv);
    }
  }
}

/// One bank, in the order its random numbers are drawn: sections, near strip, walls and reeds,
/// objects, landmark, far strip.
void buildBank(World& w, int side_i, int sign, double bmin, double bmax, Waterline* waterline,
               const std::vector<Eigen::Vector2d>& r) {
  Bank bank(w, side_i, sign, bmin, bmax, waterline);
  planSections(bank);
  NearGrid grid = layNearGrid(bank);
  smoothNearNormals(grid, sign);
  meshNearGrid(w, grid, bank);
  placeWallsAndReeds(w, bank, grid);
  placeObjects(w, bank);
  placeLandmark(w, bank);
  buildFarStrip(w, bank, r);
}

}  // namespace

EstuaryGenerator::EstuaryGenerator(SceneOptions options) : options_(std::move(options)) { options_.validate(); }

Estuary EstuaryGenerator::generate(const std::vector<Eigen::Vector2d>& route, std::uint64_t seed) const {
  const std::vector<Eigen::Vector2d> r = checkedRoute(route, options_);
  const SceneOptions& o = options_;
  Estuary out;
  out.route_m = route;
  out.seed = seed;
  out.options = o;

  std::mt19937_64 rng(seed);
  World w(o, rng, r);
  buildBank(w, 0, +1, o.port_bank_min_m, o.port_bank_max_m, &out.port_waterline, r);
  buildBank(w, 1, -1, o.starboard_bank_min_m, o.starboard_bank_max_m, &out.starboard_waterline, r);

  for (auto& [key, mesh] : w.acc) {
    if (mesh.triangles.empty()) continue;
    mesh.far_field = std::get<0>(key) >= kFarTileBase;
    for (const auto& v : mesh.vertices_m) out.extent_m.extend(Eigen::Vector2d(v.x(), v.y()));
    out.meshes.push_back(std::move(mesh));
  }
  return out;
}

}  // namespace tamar::scenes
