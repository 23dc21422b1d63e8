// EstuaryRenderer: ordinary VTK, drawn into an OSMesa context (offscreen_context.cpp and
// scenes/gl_shim explain the one linking trick). docs/rendering.md describes the design and the
// depth-precision and speed measurements.
#include "tamar/scenes/renderer.hpp"

#include <GL/osmesa.h>
#include <vtkActor.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCuller.h>
#include <vtkCullerCollection.h>
#include <vtkObjectFactory.h>
#include <vtkFloatArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkImageData.h>
#include <vtkLight.h>
#include <vtkMatrix4x4.h>
#include <vtkOpenGLFramebufferObject.h>
#include <vtkOpenGLRenderWindow.h>
#include <vtkOpenGLState.h>
#include <vtkPlane.h>
#include <vtkPlaneCollection.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkShaderProperty.h>
#include <vtkSkybox.h>
#include <vtkSmartPointer.h>
#include <vtkTexture.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <ctime>
#include <cmath>
#include <deque>
#include <exception>
#include <limits>
#include <map>
#include <mutex>
#include <thread>
#include <tuple>
#include <unordered_map>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "tamar/scenes/offscreen_context.hpp"
#include "tamar/scenes/textures.hpp"

namespace tamar::scenes {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// CPU time of the process (all threads), ms.
double processCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

/// Wall and process-CPU time of one stage.
struct Stopwatch {
  Clock::time_point wall0 = Clock::now();
  double cpu0 = processCpuMs();
  double wall() const { return msSince(wall0); }
  double cpu() const { return processCpuMs() - cpu0; }
};

/// cv BGR image (row 0 at the top) -> VTK RGB image data (row 0 at the bottom).
vtkSmartPointer<vtkImageData> toVtkImage(const cv::Mat& bgr) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  cv::flip(rgb, rgb, 0);
  auto img = vtkSmartPointer<vtkImageData>::New();
  img->SetDimensions(rgb.cols, rgb.rows, 1);
  img->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  auto* dst = static_cast<unsigned char*>(img->GetScalarPointer());
  for (int r = 0; r < rgb.rows; ++r) std::copy_n(rgb.ptr<unsigned char>(r), rgb.cols * 3, dst + r * rgb.cols * 3);
  return img;
}

vtkSmartPointer<vtkPolyData> toPolyData(const Mesh& m) {
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToFloat();
  pts->SetNumberOfPoints(static_cast<vtkIdType>(m.vertices_m.size()));
  auto nrm = vtkSmartPointer<vtkFloatArray>::New();
  nrm->SetNumberOfComponents(3);
  nrm->SetNumberOfTuples(static_cast<vtkIdType>(m.vertices_m.size()));
  auto tc = vtkSmartPointer<vtkFloatArray>::New();
  tc->SetNumberOfComponents(2);
  tc->SetNumberOfTuples(static_cast<vtkIdType>(m.vertices_m.size()));
  for (std::size_t i = 0; i < m.vertices_m.size(); ++i) {
    const auto id = static_cast<vtkIdType>(i);
    pts->SetPoint(id, m.vertices_m[i].x(), m.vertices_m[i].y(), m.vertices_m[i].z());
    const float n[3] = {m.normals[i].x(), m.normals[i].y(), m.normals[i].z()};
    nrm->SetTypedTuple(id, n);
    const float t[2] = {m.uv[i].x(), m.uv[i].y()};
    tc->SetTypedTuple(id, t);
  }
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  for (const auto& t : m.triangles) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    cells->InsertNextCell(3, ids);
  }
  auto pd = vtkSmartPointer<vtkPolyData>::New();
  pd->SetPoints(pts);
  pd->SetPolys(cells);
  pd->GetPointData()->SetNormals(nrm);
  pd->GetPointData()->SetTCoords(tc);
  return pd;
}

/// RGB of the turbid estuary water, seen straight down.
const Eigen::Vector3f kWaterBody(0.17f, 0.21f, 0.17f);

/// Alpha steps between classes in the colour buffer (class k -> alpha k * kLabelStep / 255).
constexpr int kLabelStep = 60;

/// The pixel class of a material (labels.png): 2 land and vegetation, 3 structures, 4 boats.
int labelOf(Material m) {
  switch (m) {
    case Material::kStone: case Material::kBrick: case Material::kRoof: case Material::kTestWhite:
    case Material::kTestChecker: case Material::kTestBlack:
      return kLabelStructure;
    case Material::kHull: case Material::kCabin:
      return kLabelBoat;
    default:
      return kLabelLand;
  }
}

bool isTestMaterial(Material m) {
  return m == Material::kTestWhite || m == Material::kTestChecker || m == Material::kTestBlack;
}

/// Fragment shader replacements shared by every scene actor.
struct ShaderSetup {
  DepthMode depth_mode = DepthMode::kLogarithmic;
  double near_m = 0.5, far_m = 20000.0;
  double haze_visibility_m = 0.0;  ///< 0: no haze
  Eigen::Vector3d haze_rgb{0.82, 0.84, 0.86};

  /// `label`: the pixel class (labelOf) written to the alpha channel; `tcoord_impl`: replaces
  /// VTK's texture lookup (the water's reflection), empty for VTK's own.
  void apply(vtkActor* actor, bool haze, int label, const std::string& tcoord_impl = {},
             bool exact_depth = false) const {
    vtkShaderProperty* sp = actor->GetShaderProperty();
    // gl_FragCoord.w = 1 / w_clip = 1 / z_cam for a perspective projection: the metric depth of
    // the fragment, in float precision, whatever the depth buffer does with it.
    const double log_fn = std::log(far_m / near_m);
    char buf[320];
    if (depth_mode == DepthMode::kLogarithmicFragment || (exact_depth && depth_mode == DepthMode::kLogarithmic)) {
      // Logarithmic depth: d = ln(z / near) / ln(far / near), uniform relative precision
      // (2^-24 ln(far/near) ~ 6e-7 of z for 0.5 m .. 20 km), exact per fragment.
      std::snprintf(buf, sizeof buf,
                    "gl_FragDepth = clamp(log((1.0 / gl_FragCoord.w) / %.9g) / %.9g, 0.0, 0.99999994);\n", near_m,
                    log_fn);
      sp->AddFragmentShaderReplacement("//VTK::Depth::Impl", true, buf, false);
    } else if (depth_mode == DepthMode::kLogarithmic) {
      // The same d at the vertices: z_clip = w (2 d - 1), so that z_ndc = 2 d - 1 (w = z_cam for
      // a perspective projection). The fragment shader then leaves the depth alone and llvmpipe
      // tests it before shading (bench_render under callgrind: 5 % fewer instructions a frame
      // than with gl_FragDepth everywhere). Across a triangle d is interpolated linearly on
      // screen, where ln z is not:
      // the error is 0 for constant depth and at most ~ln(z_max/z_min)^2 / 8 of z (interpolated
      // depths lie behind the surface). Behind the near plane (w < near) z_clip continues along
      // the tangent of w (2 d - 1) at w = near, so that z_clip + w is convex in w: a triangle
      // crossing the near plane is then clipped in front of it, never beyond (no hole); the
      // cut may fall behind the eye for a triangle far larger than its distance, where the
      // side planes clip it (the detail meshes' triangles are a few metres at most).
      std::snprintf(buf, sizeof buf,
                    "//VTK::PositionVC::Impl\n"
                    "  { float w = gl_Position.w;\n"
                    "    gl_Position.z = w >= %.9g ? w * (2.0 * log(w / %.9g) / %.9g - 1.0)\n"
                    "                            : -w + 2.0 * (w - %.9g) / %.9g; }\n",
                    near_m, near_m, log_fn, near_m, log_fn);
      sp->AddVertexShaderReplacement("//VTK::PositionVC::Impl", true, buf, false);
    }
    std::string code = tcoord_impl.empty() ? std::string("//VTK::TCoord::Impl\n") : tcoord_impl;
    if (haze && haze_visibility_m > 0.0) {
      char buf[400];
      std::snprintf(buf, sizeof buf,
                    "  gl_FragData[0].rgb = mix(vec3(%.4f, %.4f, %.4f), gl_FragData[0].rgb,"
                    " exp(-(1.0 / gl_FragCoord.w) / %.6g));\n",
                    haze_rgb.x(), haze_rgb.y(), haze_rgb.z(), haze_visibility_m);
      code += buf;
    }
    // The class label rides in the alpha channel (blending is off: renderer.cpp, render()).
    code += "  gl_FragData[0].a = " + std::to_string(kLabelStep * label) + ".0 / 255.0;\n";
    sp->AddFragmentShaderReplacement("//VTK::TCoord::Impl", true, code, false);
    if (clip_plane) actor->GetMapper()->AddClippingPlane(clip_plane);
  }
  vtkPlane* clip_plane = nullptr;  ///< z >= level: the mirror pass drops what lies under the water
};

struct SceneActor {
  vtkSmartPointer<vtkActor> actor;
  Eigen::AlignedBox3f bounds;
  std::size_t triangles = 0;
  bool detail = false;
  bool early_depth = false;  ///< per-vertex depth, so llvmpipe tests the depth before shading
  float distance_m = 0.0f;   ///< from the (mirrored) camera to the bounds; cullActors sets it
};

/// Orders what VTK draws. VTK hands its cullers the list of visible props each frame, and they
/// may reorder it (as vtkFrustumCoverageCuller's front-to-back sorting does, by bounding-sphere
/// coverage). Here: first the meshes with exact per-fragment depth (terrain, quays, buildings:
/// shaded wherever they are rasterised, whatever the order), in the scene's order; then the water;
/// then the meshes with per-vertex depth, nearest first, so that llvmpipe's early depth test skips
/// the shading of what is already hidden; the sky last (see Impl::make). Opaque surfaces give the
/// same pixels in any order but where two lie at exactly the same depth.
class DrawOrderCuller : public vtkCuller {
 public:
  static DrawOrderCuller* New();
  vtkTypeMacro(DrawOrderCuller, vtkCuller);

  /// `actors` must outlive the culler and not be reallocated.
  void configure(const std::vector<SceneActor>* actors, const vtkProp* water, const vtkProp* sky) {
    actors_ = actors;
    water_ = water;
    sky_ = sky;
    rank_.clear();
    for (std::size_t i = 0; i < actors->size(); ++i) rank_[(*actors)[i].actor.GetPointer()] = i;
  }
  double Cull(vtkRenderer*, vtkProp** props, int& count, int&) override {
    // (group, distance, scene order): unknown props keep their place among the first group.
    auto key = [&](const vtkProp* p) {
      if (p == sky_) return std::make_tuple(3, 0.0f, std::size_t{0});
      if (p == water_) return std::make_tuple(1, 0.0f, std::size_t{0});
      const auto it = rank_.find(p);
      if (it == rank_.end()) return std::make_tuple(0, 0.0f, std::size_t{0});
      const SceneActor& a = (*actors_)[it->second];
      return a.early_depth ? std::make_tuple(2, a.distance_m, it->second) : std::make_tuple(0, 0.0f, it->second);
    };
    std::stable_sort(props, props + count, [&](const vtkProp* a, const vtkProp* b) { return key(a) < key(b); });
    return 0.0;
  }

 private:
  const std::vector<SceneActor>* actors_ = nullptr;
  const vtkProp* water_ = nullptr;
  const vtkProp* sky_ = nullptr;
  std::unordered_map<const vtkProp*, std::size_t> rank_;
};
vtkStandardNewMacro(DrawOrderCuller);

/// Builds one actor per mesh, textures shared per material.
std::vector<SceneActor> buildActors(const Estuary& estuary, const ShaderSetup& shaders, vtkRenderer* renderer) {
  std::vector<vtkSmartPointer<vtkTexture>> textures(kMaterialCount);
  std::vector<SceneActor> out;
  for (const Mesh& m : estuary.meshes) {
    if (m.triangles.empty()) continue;
    const int mi = static_cast<int>(m.material);
    if (!textures[mi]) {
      auto tex = vtkSmartPointer<vtkTexture>::New();
      tex->SetInputData(toVtkImage(makeTexture(m.material, estuary.seed)));
      tex->InterpolateOn();
      tex->RepeatOn();
      // Anisotropic filtering (VTK's default 4x) costs llvmpipe ~10x the fragment time.
      tex->SetMaximumAnisotropicFiltering(1.0);
      tex->MipmapOn();
      textures[mi] = tex;
    }
    auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper->SetInputData(toPolyData(m));
    mapper->ScalarVisibilityOff();
    mapper->StaticOn();  // the geometry never changes: skip VTK's pipeline checks each frame
    auto actor = vtkSmartPointer<vtkActor>::New();
    actor->SetMapper(mapper);
    actor->SetTexture(textures[mi]);
    vtkProperty* p = actor->GetProperty();
    p->SetColor(1.0, 1.0, 1.0);
    if (isTestMaterial(m.material)) {
      p->SetAmbient(1.0);
      p->SetDiffuse(0.0);
      p->SetSpecular(0.0);
    } else {
      p->SetAmbient(0.42);
      p->SetDiffuse(0.72);
      p->SetSpecular(m.material == Material::kStone || m.material == Material::kHull ? 0.08 : 0.0);
      p->SetSpecularPower(20.0);
    }
    p->BackfaceCullingOff();
    // Per-vertex logarithmic depth on the detail meshes (trees, reeds, boats: small triangles,
    // deep overlap, where the early depth test pays) and on the far strip (>= ~400 m away, most
    // of it hidden behind the near bank; its triangles span at most ~1.35x in distance, so the
    // interpolation puts its depth at most ~1.2 % of z behind the surface). Terrain near the
    // water, quays and buildings are large triangles seen at grazing angles and keep the exact
    // depth.
    const bool early_depth = m.detail || m.far_field;
    shaders.apply(actor, !isTestMaterial(m.material), labelOf(m.material), {}, !early_depth);
    renderer->AddActor(actor);
    out.push_back({actor, m.bounds(), m.triangles.size(), m.detail, early_depth});
  }
  return out;
}

/// The water's fragment code: the mirror image of the world (the texture, drawn by the mirror
/// pass at the canvas's own pixels, so looked up at gl_FragCoord) displaced by the per-vertex
/// offset from the wave slopes (tcoords), Fresnel-blended (Schlick, F0 = 0.02) over the turbid
/// water colour; where the mirror image holds no geometry (alpha 0) the per-vertex sky reflection
/// stays. The sun glint (specular) computed before is kept.
std::string waterReflectionShader(int cw, int ch) {
  char buf[1200];
  std::snprintf(buf, sizeof buf,
                "  {\n"
                "    vec2 rtc = gl_FragCoord.xy * vec2(%.9g, %.9g) + tcoordVCVSOutput.st;\n"
                "    vec4 refl = texture(actortexture, rtc);\n"
                "    float w = clamp(refl.a * 5.0, 0.0, 1.0);\n"
                "    float cosi = clamp(abs(dot(normalize(normalVCVSOutput), normalize(-vertexVCVSOutput.xyz))), 0.0, 1.0);\n"
                "    float F = 0.02 + 0.98 * pow(1.0 - cosi, 5.0);\n"
                "    vec3 world = F * 0.9 * refl.rgb + (1.0 - F) * vec3(%.4f, %.4f, %.4f);\n"
                "    gl_FragData[0].rgb += w * (world - vertexColorVSOutput.rgb);\n"
                "  }\n",
                1.0 / cw, 1.0 / ch, kWaterBody.x(), kWaterBody.y(), kWaterBody.z());
  return buf;
}

/// Edge padding of the mirror image (RGBA, GL rows bottom-up, alpha 0 where it drew nothing).
/// 1. The mirrored world ends, in each column, at the farthest waterline below the horizon (its
///    top edge); the water just in front of that waterline looks it up at the edge, where the
///    coarse mirror (reflection_scale) cannot place it to a texel and the bilinear lookup would
///    read half nothing (the sky reflection: a bright line at the foot of every bank). The top
///    texel of each column is repeated kUp texels upwards; the main pass hides those rows (they
///    lie behind the object standing on that waterline), so nothing else reads them.
/// 2. Every other empty texel next to a drawn one (8-neighbourhood) takes that texel's colour,
///    its alpha staying 0: the bilinear lookup at the edges of the mirror image then blends the
///    world's colour with its fading alpha, never the clear colour.
void padMirrorEdges(std::uint8_t* rgba, int w, int h) {
  constexpr int kUp = 2;
  auto at = [&](int r, int c) { return rgba + 4 * (static_cast<std::size_t>(r) * static_cast<std::size_t>(w) + static_cast<std::size_t>(c)); };
  for (int c = 0; c < w; ++c) {
    int top = h - 1;
    while (top >= 0 && at(top, c)[3] == 0) --top;
    if (top < 0) continue;
    for (int r = top + 1; r <= std::min(h - 1, top + kUp); ++r) std::copy_n(at(top, c), 4, at(r, c));
  }
  static constexpr int kDr[8] = {-1, 1, 0, 0, -1, -1, 1, 1}, kDc[8] = {0, 0, -1, 1, -1, 1, -1, 1};
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      std::uint8_t* q = at(r, c);
      if (q[3] != 0) continue;
      for (int k = 0; k < 8; ++k) {
        const int rr = r + kDr[k], cc = c + kDc[k];
        if (rr < 0 || rr >= h || cc < 0 || cc >= w) continue;
        const std::uint8_t* p = at(rr, cc);
        if (p[3] == 0) continue;
        q[0] = p[0], q[1] = p[1], q[2] = p[2];
        break;
      }
    }
}

/// Colour (RGBA8) and window depth (float) of the region (0, 0) .. (w, h) of what VTK drew, GL
/// rows (bottom-up), read from VTK's own render framebuffer (configureWindow: nothing is blitted).
/// Either output may be null.
void readDrawn(vtkGenericOpenGLRenderWindow* window, int w, int h, std::uint8_t* rgba, float* depth) {
  vtkOpenGLState* state = window->GetState();
  state->PushReadFramebufferBinding();
  window->GetRenderFramebuffer()->Bind(GL_READ_FRAMEBUFFER);
  window->GetRenderFramebuffer()->ActivateReadBuffer(0);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  if (rgba) glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
  if (depth) glReadPixels(0, 0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, depth);
  state->PopReadFramebufferBinding();
}

void configureWindow(vtkGenericOpenGLRenderWindow* window, int w, int h) {
  // VTK draws into a framebuffer of its own and would then blit it, colour and depth, into a
  // display framebuffer and that into OSMesa's buffer: two full-canvas copies per pass, which
  // llvmpipe makes on the CPU. readDrawn() reads the pixels where VTK drew them instead, the same
  // pixels (images, labels and depth bit-identical; bench_render: ~8 ms less CPU a frame,
  // docs/rendering.md "Pipelined rendering").
  window->SwapBuffersOff();
  window->SetFrameBlitModeToNoBlit();
  window->SetSize(w, h);
  window->SetMultiSamples(0);
  window->SetReadyForRendering(true);
  window->SetIsCurrent(true);
  window->SetSupportsOpenGL(true);
  window->SetOffScreenRendering(false);
}

}  // namespace

struct EstuaryRenderer::Impl {
  // Canvas: the undistorted pinhole view drawn by OpenGL, covering every distorted pixel.
  int cw = 0, ch = 0;
  double cfx = 0, cfy = 0, ccx = 0, ccy = 0;
  bool distorted = false;
  cv::Mat map_x, map_y;  ///< output pixel -> canvas pixel (bottom-up rows), CV_32F
  // The same maps in OpenCV's fixed-point form, converted once (cv::remap otherwise converts the
  // float maps on every call): bilinear (CV_16SC2 + CV_16UC1 weights) and nearest (CV_16SC2).
  cv::Mat lin_xy, lin_w, nn_xy;

  std::unique_ptr<OffscreenContext> ctx;
  vtkNew<vtkGenericOpenGLRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkMatrix4x4> projection;
  std::vector<SceneActor> actors;
  ShaderSetup shaders;
  SceneOptions options;

  // Water.
  SurfaceSampler surface;
  cv::Mat sky_bgr;
  vtkSmartPointer<vtkPolyData> water;
  vtkSmartPointer<vtkActor> water_actor;
  std::vector<double> ring_r;
  int sectors = 0;
  vtkSmartPointer<vtkSkybox> skybox;
  vtkNew<DrawOrderCuller> order;
  std::vector<float> depth_raw;
  cv::Mat rgba_raw;  ///< the canvas read back (render(): finished in this thread, no copy)
  vtkSmartPointer<vtkLight> light;

  // Reflection (mirror pass about the mean water plane z = 0).
  vtkSmartPointer<vtkPlane> clip_plane;
  vtkSmartPointer<vtkImageData> refl_image;  ///< rw x rh RGBA, GL rows (bottom-up)
  std::vector<float> refl_depth;             ///< rw x rh window depth of the mirror pass, GL rows
  int rw = 0, rh = 0;

  static std::unique_ptr<Impl> make(const Estuary& estuary, const PinholeRadtan& camera, SurfaceSampler surface);
  // make()'s stages, in order.
  void fitCanvas(const PinholeRadtan& camera);
  void buildWarpMaps(const PinholeRadtan& camera);
  void openWindow();
  void configureShaders(const SceneOptions& o);
  void addSun(const SceneOptions& o);
  void addSky(const SceneOptions& o, std::uint64_t seed);
  void addClipPlane();
  void buildWaterMesh(const SceneOptions& o);
  void addWaterActor(const SceneOptions& o);
  std::string attachReflection(const SceneOptions& o);
  void setProjection(const SceneOptions& o);
  // render()'s stages.
  void aimCamera(const Eigen::Isometry3d& T_world_cam);
  std::size_t drawMirrorPass(const Eigen::Isometry3d& T_world_cam);
  // updateWater()'s per-vertex stages (called from several threads: const).
  Eigen::Vector2d canvasPixel(const Eigen::Vector3d& d_cam) const;
  double mirrorDepth(const Eigen::Vector2d& px, double log_fn) const;
  Eigen::Vector2d reflectionOffset(const Eigen::Vector3d& v, const Eigen::Vector3d& view, const Eigen::Vector3d& refl,
                                   const Eigen::Vector3d& p, const Eigen::Matrix3d& R_cam_world, double log_fn) const;
  Eigen::Vector3f waterColour(const Eigen::Vector3d& view, const Eigen::Vector3d& n, Eigen::Vector3d refl) const;
};

/// Held while a scene is built or destroyed: VTK's object creation and teardown (factories,
/// reference counting with garbage collection, OSMesa context creation) are not promised to be
/// safe from several threads at once; drawing with separate scenes is what runs in parallel.
static std::mutex& sceneLifecycleMutex() {
  static std::mutex m;
  return m;
}

/// The whole scene of one renderer: canvas, warp maps, OSMesa context, VTK actors, water, sky.
std::unique_ptr<EstuaryRenderer::Impl> EstuaryRenderer::Impl::make(const Estuary& estuary, const PinholeRadtan& camera,
                                                                   SurfaceSampler surface) {
  const std::lock_guard lock(sceneLifecycleMutex());
  auto impl = std::make_unique<Impl>();
  Impl& I = *impl;
  I.options = estuary.options;
  I.surface = std::move(surface);
  const SceneOptions& o = estuary.options;
  I.fitCanvas(camera);
  I.buildWarpMaps(camera);
  I.openWindow();
  I.configureShaders(o);
  I.addSun(o);
  I.addSky(o, estuary.seed);
  if (o.reflections) I.addClipPlane();
  I.actors = buildActors(estuary, I.shaders, I.renderer);
  I.buildWaterMesh(o);
  I.addWaterActor(o);
  // The sky is drawn last: it writes no depth of its own (z = w), so the early depth test skips
  // its per-pixel shading (two atan and a texture lookup) wherever the scene or the water already
  // covers the pixel. Drawn first, it was shaded over the whole canvas (bench_render under
  // callgrind: 16 % more instructions in llvmpipe's rasterisers; the image is the same but for 2
  // pixels at a depth edge).
  I.renderer->RemoveActor(I.skybox);
  I.renderer->AddActor(I.skybox);
  I.order->configure(&I.actors, I.water_actor, I.skybox);
  I.renderer->GetCullers()->AddItem(I.order);
  I.setProjection(o);
  return impl;
}

EstuaryRenderer::EstuaryRenderer(const Estuary& estuary, const PinholeRadtan& camera, SurfaceSampler surface,
                                 int draw_threads)
    : camera_(camera), draw_threads_(draw_threads) {
  camera_.validate();
  estuary.options.validate();
  if (draw_threads < 0 || draw_threads > 16) throw std::invalid_argument("EstuaryRenderer: draw_threads must be in 0..16");
  if (draw_threads == 0) {
    impl_ = Impl::make(estuary, camera_, std::move(surface));
    base_ = impl_.get();
  } else {
    startPipeline(&estuary, std::move(surface), draw_threads);
  }
  for (const auto& a : base_->actors) scene_triangles_ += a.triangles;
}

/// Canvas bounds: undistort every border pixel of the output image.
void EstuaryRenderer::Impl::fitCanvas(const PinholeRadtan& camera) {
  distorted = camera.k1 != 0.0 || camera.k2 != 0.0 || camera.p1 != 0.0 || camera.p2 != 0.0;
  double mx0 = 1e9, mx1 = -1e9, my0 = 1e9, my1 = -1e9;
  auto visit = [&](double u, double v) {
    const Eigen::Vector3d m = camera.unproject({u, v});
    mx0 = std::min(mx0, m.x());
    mx1 = std::max(mx1, m.x());
    my0 = std::min(my0, m.y());
    my1 = std::max(my1, m.y());
  };
  const int W = camera.width_px, H = camera.height_px;
  for (int u = 0; u < W; ++u) visit(u - 0.5, -0.5), visit(u - 0.5, H - 0.5);
  for (int v = 0; v < H; ++v) visit(-0.5, v - 0.5), visit(W - 0.5, v - 0.5);
  visit(W - 0.5, H - 0.5);
  cfx = camera.fx_px;
  cfy = camera.fy_px;
  if (distorted) {
    const double margin = 2.0;
    ccx = margin - 0.5 - cfx * mx0;
    ccy = margin - 0.5 - cfy * my0;
    cw = static_cast<int>(std::ceil(cfx * (mx1 - mx0) + 2 * margin));
    ch = static_cast<int>(std::ceil(cfy * (my1 - my0) + 2 * margin));
    if (cw > 3 * W || ch > 3 * H)
      throw std::invalid_argument("EstuaryRenderer: distortion too strong (undistorted canvas > 3x the image)");
  } else {
    ccx = camera.cx_px;
    ccy = camera.cy_px;
    cw = W;
    ch = H;
  }
}

/// Warp maps: each output pixel samples the canvas where its undistorted ray lands.
void EstuaryRenderer::Impl::buildWarpMaps(const PinholeRadtan& camera) {
  const int W = camera.width_px, H = camera.height_px;
  map_x.create(H, W, CV_32F);
  map_y.create(H, W, CV_32F);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector3d m = distorted ? camera.unproject({static_cast<double>(u), static_cast<double>(v)})
                                          : Eigen::Vector3d((u - camera.cx_px) / camera.fx_px,
                                                            (v - camera.cy_px) / camera.fy_px, 1.0);
      map_x.at<float>(v, u) = static_cast<float>(cfx * m.x() + ccx);
      map_y.at<float>(v, u) = static_cast<float>(ch - 1 - (cfy * m.y() + ccy));  // GL rows bottom-up
    }
  cv::convertMaps(map_x, map_y, lin_xy, lin_w, CV_16SC2, false);
  cv::convertMaps(map_x, map_y, nn_xy, cv::noArray(), CV_16SC2, true);
}

/// The off-screen context, the window of the canvas's size and the renderer (no culler, no
/// automatic light, no blending).
void EstuaryRenderer::Impl::openWindow() {
  ctx = std::make_unique<OffscreenContext>(cw, ch);
  configureWindow(window, cw, ch);
  window->AddRenderer(renderer);
  renderer->GetCullers()->RemoveAllItems();  // our own frustum + LOD culling below
  renderer->AutomaticLightCreationOff();
  renderer->RemoveAllLights();
  renderer->SetBackground(0.8, 0.84, 0.88);
  // The class label is written to the alpha channel: blending must not mix it into the colour
  // (nothing in the scene is translucent). VTK enables blending when a frame starts, so it is
  // switched off at the renderer's start, before any actor draws.
  vtkNew<vtkCallbackCommand> no_blend;
  no_blend->SetClientData(window.GetPointer());
  no_blend->SetCallback([](vtkObject*, unsigned long, void* win, void*) {
    static_cast<vtkOpenGLRenderWindow*>(win)->GetState()->vtkglDisable(GL_BLEND);
  });
  renderer->AddObserver(vtkCommand::StartEvent, no_blend);
}

void EstuaryRenderer::Impl::configureShaders(const SceneOptions& o) {
  shaders.depth_mode = o.depth_mode;
  shaders.near_m = o.near_clip_m;
  shaders.far_m = o.far_clip_m;
  shaders.haze_visibility_m = o.haze_visibility_m;
}

void EstuaryRenderer::Impl::addSun(const SceneOptions& o) {
  const Eigen::Vector3d sun = sunDirection(o);
  vtkNew<vtkLight> sun_light;
  sun_light->SetLightTypeToSceneLight();
  sun_light->SetPositional(false);
  sun_light->SetPosition(sun.x() * 1e4, sun.y() * 1e4, sun.z() * 1e4);
  sun_light->SetFocalPoint(0, 0, 0);
  sun_light->SetColor(1.0, 0.97, 0.92);
  sun_light->SetIntensity(1.0);
  renderer->AddLight(sun_light);
  light = sun_light;
}

/// Sky: a skybox with the panorama (VTK's sphere projection, see textures.hpp).
void EstuaryRenderer::Impl::addSky(const SceneOptions& o, std::uint64_t seed) {
  sky_bgr = makeSkyPanorama(o, seed);
  auto tex = vtkSmartPointer<vtkTexture>::New();
  tex->SetInputData(toVtkImage(sky_bgr));
  tex->InterpolateOn();
  tex->RepeatOn();
  // No mipmaps: the panorama (1024 texels for 360 degrees) is always magnified on screen (~4.5x
  // for flea3Default), and at the azimuth where VTK's sphere projection wraps its u coordinate
  // (atan's jump from +pi to -pi) the texture-coordinate derivative is huge, so a mipmapped lookup
  // read the coarsest level there: a vertical blue line through the sky at one azimuth.
  tex->MipmapOff();
  skybox = vtkSmartPointer<vtkSkybox>::New();
  skybox->SetTexture(tex);
  skybox->SetProjectionToSphere();
  skybox->SetFloorPlane(0.0, 0.0, 1.0, 0.0);
  skybox->SetFloorRight(1.0, 0.0, 0.0);
  renderer->AddActor(skybox);
}

/// One clipping plane on every scene actor: far below everything in the main pass, the water
/// plane in the mirror pass (what lies under the water must not show in its reflection).
void EstuaryRenderer::Impl::addClipPlane() {
  clip_plane = vtkSmartPointer<vtkPlane>::New();
  clip_plane->SetNormal(0.0, 0.0, 1.0);
  clip_plane->SetOrigin(0.0, 0.0, -1e5);
  shaders.clip_plane = clip_plane;
}

/// Water: a polar grid around the camera, rings spaced geometrically out to the far clip (the
/// vertices are placed per frame by updateWater).
void EstuaryRenderer::Impl::buildWaterMesh(const SceneOptions& o) {
  sectors = o.water_sectors;
  const double r0 = 0.4, r1 = 0.9 * o.far_clip_m;
  for (int i = 0; i < o.water_rings; ++i) ring_r.push_back(r0 * std::pow(r1 / r0, static_cast<double>(i) / (o.water_rings - 1)));
  const int nv = o.water_rings * (sectors + 1);
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToFloat();
  pts->SetNumberOfPoints(nv);
  auto nrm = vtkSmartPointer<vtkFloatArray>::New();
  nrm->SetNumberOfComponents(3);
  nrm->SetNumberOfTuples(nv);
  auto col = vtkSmartPointer<vtkUnsignedCharArray>::New();
  col->SetNumberOfComponents(3);
  col->SetNumberOfTuples(nv);
  col->SetName("water_rgb");
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  for (int i = 0; i + 1 < o.water_rings; ++i)
    for (int j = 0; j < sectors; ++j) {
      const vtkIdType a = i * (sectors + 1) + j, b = a + 1, c = a + (sectors + 1), d = c + 1;
      const vtkIdType t0[3] = {a, b, d}, t1[3] = {a, d, c};
      cells->InsertNextCell(3, t0);
      cells->InsertNextCell(3, t1);
    }
  water = vtkSmartPointer<vtkPolyData>::New();
  water->SetPoints(pts);
  water->SetPolys(cells);
  water->GetPointData()->SetNormals(nrm);
  water->GetPointData()->SetScalars(col);
  if (o.reflections) {
    auto tc = vtkSmartPointer<vtkFloatArray>::New();  // offset of the reflection lookup (canvas units)
    tc->SetNumberOfComponents(2);
    tc->SetNumberOfTuples(nv);
    tc->Fill(0.0);
    water->GetPointData()->SetTCoords(tc);
  }
}

/// The water's actor: Fresnel-weighted sky colour per vertex, the sun's glint as specular, and
/// the reflection texture when reflections are on.
void EstuaryRenderer::Impl::addWaterActor(const SceneOptions& o) {
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(water);
  mapper->SetColorModeToDirectScalars();
  mapper->ScalarVisibilityOn();
  water_actor = vtkSmartPointer<vtkActor>::New();
  water_actor->SetMapper(mapper);
  vtkProperty* p = water_actor->GetProperty();
  // Colour = Fresnel-weighted sky reflection (per vertex, updateWater); sun glint = specular.
  p->SetAmbient(1.0);
  p->SetDiffuse(0.0);
  p->SetSpecular(1.0);
  p->SetSpecularPower(300.0);
  p->SetSpecularColor(1.0, 0.97, 0.9);
  p->BackfaceCullingOff();
  const std::string tcoord_impl = o.reflections ? attachReflection(o) : std::string();
  shaders.apply(water_actor, true, kLabelWater, tcoord_impl, true);
  renderer->AddActor(water_actor);
}

/// The mirror pass's image as the water's texture; returns the shader code that looks it up.
std::string EstuaryRenderer::Impl::attachReflection(const SceneOptions& o) {
  rw = std::max(8, static_cast<int>(std::lround(o.reflection_scale * cw)));
  rh = std::max(8, static_cast<int>(std::lround(o.reflection_scale * ch)));
  refl_image = vtkSmartPointer<vtkImageData>::New();
  refl_image->SetDimensions(rw, rh, 1);
  refl_image->AllocateScalars(VTK_UNSIGNED_CHAR, 4);
  std::fill_n(static_cast<unsigned char*>(refl_image->GetScalarPointer()), 4 * rw * rh, 0);
  refl_depth.assign(static_cast<std::size_t>(rw) * static_cast<std::size_t>(rh), 1.0f);
  auto tex = vtkSmartPointer<vtkTexture>::New();
  tex->SetInputData(refl_image);
  tex->InterpolateOn();
  tex->RepeatOff();
  tex->EdgeClampOn();
  tex->MipmapOff();
  tex->SetMaximumAnisotropicFiltering(1.0);
  water_actor->SetTexture(tex);
  water_actor->ForceOpaqueOn();  // an RGBA texture would send it to the translucent pass
  return waterReflectionShader(cw, ch);
}

/// Projection: OpenCV intrinsics of the canvas as an explicit OpenGL matrix (view coordinates:
/// x right, y up, looking down -z; window rows bottom-up; pixel centres at integer + 0.5 in GL).
void EstuaryRenderer::Impl::setProjection(const SceneOptions& o) {
  const double n = o.near_clip_m, f = o.far_clip_m;
  projection->Zero();
  projection->SetElement(0, 0, 2.0 * cfx / cw);
  projection->SetElement(0, 2, 1.0 - 2.0 * (ccx + 0.5) / cw);
  projection->SetElement(1, 1, 2.0 * cfy / ch);
  projection->SetElement(1, 2, 2.0 * (ccy + 0.5) / ch - 1.0);
  projection->SetElement(2, 2, -(f + n) / (f - n));
  projection->SetElement(2, 3, -2.0 * f * n / (f - n));
  projection->SetElement(3, 2, -1.0);
  vtkCamera* cam = renderer->GetActiveCamera();
  cam->SetUseExplicitProjectionTransformMatrix(true);
  cam->SetExplicitProjectionTransformMatrix(projection);
  cam->SetClippingRange(n, f);
  depth_raw.resize(static_cast<std::size_t>(cw) * static_cast<std::size_t>(ch));
}

EstuaryRenderer::~EstuaryRenderer() {
  pipeline_.reset();  // first: its threads finish, and each destroys its own scene
  const std::lock_guard lock(sceneLifecycleMutex());
  impl_.reset();
}

cv::Size EstuaryRenderer::canvasSize() const { return {base_->cw, base_->ch}; }

namespace {

/// Frustum and level-of-detail culling of the scene actors for a camera (mirrored: the world
/// reflected about z = 0, as the mirror pass draws it). Returns the triangles left visible.
std::size_t cullActors(std::vector<SceneActor>& actors, const Eigen::Isometry3d& T_world_cam, bool mirrored,
                       const SceneOptions& o, double cfx, double cfy, double ccx, double ccy, int cw, int ch) {
  const Eigen::Vector3d p = T_world_cam.translation();
  const Eigen::Isometry3d T_cam_world = T_world_cam.inverse();
  // Frustum planes in the cam frame (canvas): a.x + b.y + c.z >= 0 inside.
  const Eigen::Vector3d planes[5] = {{cfx, 0, ccx + 0.5},
                                     {-cfx, 0, cw - 0.5 - ccx},
                                     {0, cfy, ccy + 0.5},
                                     {0, -cfy, ch - 0.5 - ccy},
                                     {0, 0, 1}};
  const Eigen::Vector3d mirror(1.0, 1.0, mirrored ? -1.0 : 1.0);
  std::size_t tris = 0;
  const Eigen::Vector3f pf = p.cast<float>().cwiseProduct(mirror.cast<float>());
  for (auto& a : actors) {
    a.distance_m = (pf - pf.cwiseMax(a.bounds.min()).cwiseMin(a.bounds.max())).norm();
    bool visible = !a.detail || a.distance_m <= o.detail_range_m;
    if (visible && mirrored && a.bounds.max().z() < 0.0f) visible = false;  // all under the water
    if (visible) {
      Eigen::Vector3d corners[8];
      for (int k = 0; k < 8; ++k)
        corners[k] = T_cam_world * a.bounds.corner(static_cast<Eigen::AlignedBox3f::CornerType>(k))
                                       .cast<double>()
                                       .cwiseProduct(mirror);
      for (const auto& pl : planes) {
        bool all_out = true;
        for (const auto& c : corners) all_out = all_out && pl.dot(c) < (pl.z() == 1 && pl.x() == 0 ? o.near_clip_m : 0.0);
        if (all_out) {
          visible = false;
          break;
        }
      }
    }
    a.actor->SetVisibility(visible);
    if (visible) tris += a.triangles;
  }
  return tris;
}

}  // namespace

void EstuaryRenderer::setSensor(const sim::CameraSensorOptions& options, double exposure_s, std::uint64_t seed) {
  if (!(exposure_s >= 0.0 && exposure_s < 1.0)) throw std::invalid_argument("EstuaryRenderer::setSensor: exposure_s must be in [0, 1)");
  if (inFlight() > 0) throw std::logic_error("EstuaryRenderer::setSensor: take the submitted frames first");
  sensor_ = std::make_unique<CameraSensor>(options, camera_, seed);
  exposure_s_ = exposure_s;
  has_last_ = false;
}

/// A frame drawn and read back: the canvas (GL rows) and what its drawing took.
struct EstuaryRenderer::Drawn {
  RenderedFrame frame;  ///< triangles, timing and cpu of the drawing stages so far
  cv::Mat rgba;         ///< CV_8UC4 canvas, alpha = label
  cv::Mat zraw;         ///< CV_32F window depth
  double t_s = 0.0;
  Eigen::Isometry3d T_start_end = Eigen::Isometry3d::Identity();
};

/// submit()/take(): draw_threads threads (or the caller) draw the submitted frames, each into
/// its own copy of the scene; one thread finishes them (warp, sensor) in submission order.
struct EstuaryRenderer::Pipeline {
  struct Job {
    std::uint64_t seq = 0;
    Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
    double t_s = 0.0;
    Eigen::Isometry3d T_start_end = Eigen::Isometry3d::Identity();
  };
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<Job> jobs;                  ///< submitted, not yet drawn
  std::map<std::uint64_t, Drawn> drawn;  ///< drawn, waiting to be finished in order
  std::size_t drawing = 0;               ///< jobs being drawn now
  std::size_t finishing = 0;             ///< frames being finished now
  std::deque<RenderedFrame> done;        ///< finished, not yet taken
  std::exception_ptr error;
  std::uint64_t next_seq = 0, next_finish = 0;
  std::size_t in_flight = 0;  ///< submitted, not taken
  std::size_t max_waiting = 2;
  bool stop = false;
  std::vector<std::unique_ptr<Impl>> scenes;  ///< one per draw thread, made and destroyed there
  std::vector<std::thread> drawers;
  std::thread finisher;

  std::size_t waiting() const { return jobs.size() + drawing + drawn.size() + finishing; }

  void fail(std::exception_ptr e) {
    {
      std::lock_guard lock(mutex);
      if (!error) error = std::move(e);
    }
    changed.notify_all();
  }

  ~Pipeline() {
    {
      std::lock_guard lock(mutex);
      stop = true;
    }
    changed.notify_all();
    for (auto& t : drawers)
      if (t.joinable()) t.join();
    if (finisher.joinable()) finisher.join();
  }
};

/// A draw thread's loop: the next submitted frame, drawn into this thread's scene, until stopped.
void EstuaryRenderer::drawLoop(Pipeline& P, Impl& scene) {
  for (;;) {
    Pipeline::Job job;
    {
      std::unique_lock lock(P.mutex);
      P.changed.wait(lock, [&] { return P.stop || (!P.error && !P.jobs.empty()); });
      if (P.stop) break;
      job = P.jobs.front();
      P.jobs.pop_front();
      ++P.drawing;
    }
    try {
      Drawn d = draw(scene, job.T_world_cam, job.t_s, /*own_buffers=*/true);
      d.T_start_end = job.T_start_end;
      {
        std::lock_guard lock(P.mutex);
        P.drawn.emplace(job.seq, std::move(d));
        --P.drawing;
      }
    } catch (...) {
      {
        std::lock_guard lock(P.mutex);
        --P.drawing;
      }
      P.fail(std::current_exception());
    }
    P.changed.notify_all();
  }
}

/// The finishing thread: frames in submission order through finish() (warp, sensor).
void EstuaryRenderer::finishLoop(Pipeline& P) {
  for (;;) {
    Drawn d;
    {
      std::unique_lock lock(P.mutex);
      P.changed.wait(lock, [&] { return P.stop || (!P.error && P.drawn.count(P.next_finish) > 0); });
      if (P.stop) return;
      auto it = P.drawn.find(P.next_finish);
      d = std::move(it->second);
      P.drawn.erase(it);
      ++P.finishing;
    }
    std::exception_ptr error;
    RenderedFrame f;
    try {
      f = finish(d);
    } catch (...) {
      error = std::current_exception();
    }
    {
      std::lock_guard lock(P.mutex);
      --P.finishing;
      ++P.next_finish;
      if (error) {
        if (!P.error) P.error = error;  // the sensor's state is unknown: no later frame is finished
      } else {
        P.done.push_back(std::move(f));
      }
    }
    P.changed.notify_all();
  }
}

void EstuaryRenderer::startPipeline(const Estuary* estuary, SurfaceSampler surface, int draw_threads) {
  pipeline_ = std::make_unique<Pipeline>();
  Pipeline& P = *pipeline_;
  P.max_waiting = static_cast<std::size_t>(draw_threads) + 2;
  P.scenes.resize(static_cast<std::size_t>(draw_threads));
  // Each draw thread makes its scene (its own OSMesa context and VTK objects), draws with it until
  // stopped, then destroys it: a GL context lives and ends in one thread.
  std::size_t built = 0;
  for (int k = 0; k < draw_threads; ++k) {
    P.drawers.emplace_back([this, &P, estuary, surface, k, &built] {
      Impl* scene = nullptr;
      try {
        auto made = Impl::make(*estuary, camera_, surface);
        scene = made.get();
        std::lock_guard lock(P.mutex);
        P.scenes[static_cast<std::size_t>(k)] = std::move(made);
      } catch (...) {
        P.fail(std::current_exception());
      }
      {
        std::lock_guard lock(P.mutex);
        ++built;  // `built` and `estuary` live until the constructor has seen every thread here
      }
      P.changed.notify_all();
      if (scene) drawLoop(P, *scene);
      std::unique_ptr<Impl> mine;
      {
        std::lock_guard lock(P.mutex);
        mine = std::move(P.scenes[static_cast<std::size_t>(k)]);
      }
      const std::lock_guard lock(sceneLifecycleMutex());
      mine.reset();
    });
  }
  P.finisher = std::thread([this, &P] { finishLoop(P); });
  if (draw_threads == 0) return;
  std::unique_lock lock(P.mutex);
  P.changed.wait(lock, [&] { return built == static_cast<std::size_t>(draw_threads); });
  if (P.error) {
    const std::exception_ptr e = P.error;
    lock.unlock();
    pipeline_.reset();  // stops and joins every thread
    std::rethrow_exception(e);
  }
  base_ = P.scenes[0].get();
}

Eigen::Isometry3d EstuaryRenderer::motionTo(const Eigen::Isometry3d& T_world_cam, double t_s) {
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  if (has_last_ && t_s > last_t_s_ && t_s - last_t_s_ <= 0.5)
    motion = exposureMotion(last_T_world_cam_, last_t_s_, T_world_cam, t_s, exposure_s_);
  has_last_ = true;
  last_T_world_cam_ = T_world_cam;
  last_t_s_ = t_s;
  return motion;
}

RenderedFrame EstuaryRenderer::render(const Eigen::Isometry3d& T_world_cam, double t_s) {
  if (inFlight() > 0) throw std::logic_error("EstuaryRenderer::render: take the submitted frames first");
  if (draw_threads_ > 0) {
    submit(T_world_cam, t_s);
    return take();
  }
  const Eigen::Isometry3d motion = motionTo(T_world_cam, t_s);
  return render(T_world_cam, t_s, motion);
}

RenderedFrame EstuaryRenderer::render(const Eigen::Isometry3d& T_world_cam, double t_s, const Eigen::Isometry3d& T_start_end) {
  if (inFlight() > 0) throw std::logic_error("EstuaryRenderer::render: take the submitted frames first");
  if (draw_threads_ > 0) {
    submitWithMotion(T_world_cam, t_s, T_start_end);
    return take();
  }
  Drawn d = draw(*impl_, T_world_cam, t_s, /*own_buffers=*/false);
  d.T_start_end = T_start_end;
  return finish(d);
}

std::size_t EstuaryRenderer::inFlight() const {
  if (!pipeline_) return 0;
  std::lock_guard lock(pipeline_->mutex);
  return pipeline_->in_flight;
}

void EstuaryRenderer::submit(const Eigen::Isometry3d& T_world_cam, double t_s) {
  if (!T_world_cam.matrix().allFinite()) throw std::invalid_argument("EstuaryRenderer::submit: pose is not finite");
  submitWithMotion(T_world_cam, t_s, motionTo(T_world_cam, t_s));
}

void EstuaryRenderer::submitWithMotion(const Eigen::Isometry3d& T_world_cam, double t_s, const Eigen::Isometry3d& T_start_end) {
  if (!T_world_cam.matrix().allFinite()) throw std::invalid_argument("EstuaryRenderer::submit: pose is not finite");
  if (!pipeline_) startPipeline(nullptr, {}, 0);  // draw_threads 0: the caller draws, one thread finishes
  Pipeline& P = *pipeline_;
  std::unique_lock lock(P.mutex);
  P.changed.wait(lock, [&] { return P.waiting() < P.max_waiting || P.error; });
  if (P.error) std::rethrow_exception(P.error);
  const std::uint64_t seq = P.next_seq++;
  ++P.in_flight;
  if (draw_threads_ > 0) {
    P.jobs.push_back(Pipeline::Job{seq, T_world_cam, t_s, T_start_end});
    lock.unlock();
    P.changed.notify_all();
    return;
  }
  ++P.drawing;
  lock.unlock();
  try {
    Drawn d = draw(*impl_, T_world_cam, t_s, /*own_buffers=*/true);
    d.T_start_end = T_start_end;
    lock.lock();
    --P.drawing;
    P.drawn.emplace(seq, std::move(d));
    lock.unlock();
  } catch (...) {
    P.fail(std::current_exception());
    throw;
  }
  P.changed.notify_all();
}

RenderedFrame EstuaryRenderer::take() {
  if (inFlight() == 0) throw std::logic_error("EstuaryRenderer::take: no frame was submitted");
  Pipeline& P = *pipeline_;
  std::unique_lock lock(P.mutex);
  P.changed.wait(lock, [&] { return !P.done.empty() || P.error; });
  if (P.done.empty()) std::rethrow_exception(P.error);
  RenderedFrame f = std::move(P.done.front());
  P.done.pop_front();
  --P.in_flight;
  return f;
}

/// The warp, depth, labels and grey (postProcess), then the sensor: everything after drawing,
/// without GL (so in any one thread at a time).
RenderedFrame EstuaryRenderer::finish(Drawn& d) {
  RenderedFrame out = std::move(d.frame);
  Stopwatch t0;
  postProcess(d.rgba, d.zraw, out, !(sensor_ && sensor_->options().enabled));
  out.timing.post_ms = t0.wall();
  out.cpu.post_ms = t0.cpu();
  out.timing.total_ms += out.timing.post_ms;
  out.cpu.total_ms += out.cpu.post_ms;
  if (sensor_) {
    t0 = Stopwatch();
    out.exposure = sensor_->expose(out, d.t_s, d.T_start_end);
    out.timing.sensor_ms = t0.wall();
    out.cpu.sensor_ms = t0.cpu();
    out.timing.total_ms += out.timing.sensor_ms;
    out.cpu.total_ms += out.cpu.sensor_ms;
  }
  return out;
}

void EstuaryRenderer::Impl::aimCamera(const Eigen::Isometry3d& T_world_cam) {
  const Eigen::Matrix3d R = T_world_cam.linear();
  const Eigen::Vector3d p = T_world_cam.translation();
  vtkCamera* cam = renderer->GetActiveCamera();
  cam->SetPosition(p.x(), p.y(), p.z());
  const Eigen::Vector3d fp = p + R.col(2), up = -R.col(1);
  cam->SetFocalPoint(fp.x(), fp.y(), fp.z());
  cam->SetViewUp(up.x(), up.y(), up.z());
  cam->SetClippingRange(options.near_clip_m, options.far_clip_m);
}

/// The mirror pass: the world reflected about z = 0 (water and sky hidden, clipped at the water
/// plane), drawn into the corner of the canvas at reflection_scale; its colour becomes the
/// water's reflection texture, its depth refl_depth. Returns the triangles drawn.
std::size_t EstuaryRenderer::Impl::drawMirrorPass(const Eigen::Isometry3d& T_world_cam) {
  const std::size_t triangles = cullActors(actors, T_world_cam, true, options, cfx, cfy, ccx, ccy, cw, ch);
  vtkCamera* cam = renderer->GetActiveCamera();
  water_actor->SetVisibility(false);
  skybox->SetVisibility(false);
  vtkNew<vtkMatrix4x4> mirror;
  mirror->SetElement(2, 2, -1.0);
  cam->SetModelTransformMatrix(mirror);
  clip_plane->SetOrigin(0.0, 0.0, 0.0);
  renderer->SetViewport(0.0, 0.0, static_cast<double>(rw) / cw, static_cast<double>(rh) / ch);
  renderer->SetBackground(0.8, 0.84, 0.88);
  renderer->SetBackgroundAlpha(0.0);
  glFrontFace(GL_CW);
  window->Render();
  glFinish();
  glFrontFace(GL_CCW);
  // Its depth: how far beyond the water each reflected object lies (updateWater).
  auto* dst = static_cast<std::uint8_t*>(refl_image->GetScalarPointer());
  readDrawn(window, rw, rh, dst, refl_depth.data());
  padMirrorEdges(dst, rw, rh);
  refl_image->Modified();
  vtkNew<vtkMatrix4x4> identity;
  cam->SetModelTransformMatrix(identity);
  clip_plane->SetOrigin(0.0, 0.0, -1e5);
  renderer->SetViewport(0.0, 0.0, 1.0, 1.0);
  renderer->SetBackgroundAlpha(1.0);
  water_actor->SetVisibility(true);
  skybox->SetVisibility(true);
  return triangles;
}

EstuaryRenderer::Drawn EstuaryRenderer::draw(Impl& I, const Eigen::Isometry3d& T_world_cam, double t_s, bool own_buffers) {
  const SceneOptions& o = I.options;
  Drawn drawn;
  drawn.t_s = t_s;
  RenderedFrame& out = drawn.frame;
  const Stopwatch t_start;
  if (!T_world_cam.matrix().allFinite()) throw std::invalid_argument("EstuaryRenderer::render: pose is not finite");
  I.ctx->makeCurrent();

  // ---- camera ----
  Stopwatch t0;
  I.aimCamera(T_world_cam);
  out.timing.scene_ms = t0.wall();
  out.cpu.scene_ms = t0.cpu();

  // ---- mirror pass: the world reflected about z = 0, drawn at reflection_scale ----
  if (o.reflections) {
    t0 = Stopwatch();
    out.triangles_drawn += I.drawMirrorPass(T_world_cam);
    out.timing.reflection_ms = t0.wall();
    out.cpu.reflection_ms = t0.cpu();
  }

  // ---- level of detail, frustum culling ----
  t0 = Stopwatch();
  out.triangles_drawn += cullActors(I.actors, T_world_cam, false, o, I.cfx, I.cfy, I.ccx, I.ccy, I.cw, I.ch);
  out.timing.scene_ms += t0.wall();
  out.cpu.scene_ms += t0.cpu();

  // ---- water mesh from the surface function ----
  t0 = Stopwatch();
  updateWater(I, T_world_cam, t_s);
  out.triangles_drawn += static_cast<std::size_t>(2 * (I.ring_r.size() - 1) * I.sectors);
  out.timing.water_ms = t0.wall();
  out.cpu.water_ms = t0.cpu();

  // ---- draw ----
  t0 = Stopwatch();
  I.window->Render();
  glFinish();
  out.timing.draw_ms = t0.wall();
  out.cpu.draw_ms = t0.cpu();

  // ---- read back (into buffers of the frame's own when it is finished in another thread) ----
  t0 = Stopwatch();
  if (own_buffers) {
    drawn.zraw.create(I.ch, I.cw, CV_32F);
    drawn.rgba.create(I.ch, I.cw, CV_8UC4);
    readDrawn(I.window, I.cw, I.ch, drawn.rgba.ptr<std::uint8_t>(), drawn.zraw.ptr<float>());
  } else {
    I.rgba_raw.create(I.ch, I.cw, CV_8UC4);
    readDrawn(I.window, I.cw, I.ch, I.rgba_raw.ptr<std::uint8_t>(), I.depth_raw.data());
    drawn.rgba = I.rgba_raw;
    drawn.zraw = cv::Mat(I.ch, I.cw, CV_32F, I.depth_raw.data());
  }
  out.timing.readback_ms = t0.wall();
  out.cpu.readback_ms = t0.cpu();
  out.timing.total_ms = t_start.wall();
  out.cpu.total_ms = t_start.cpu();
  return drawn;
}

/// Canvas pixel (GL rows, bottom-up) of a direction in the cam frame.
Eigen::Vector2d EstuaryRenderer::Impl::canvasPixel(const Eigen::Vector3d& d_cam) const {
  const double z = std::max(d_cam.z(), 0.05 * d_cam.norm());
  return Eigen::Vector2d(cfx * d_cam.x() / z + ccx, cfy * d_cam.y() / z + ccy);
}

/// Metric depth (along the optical axis) of what the mirror pass drew at canvas pixel px
/// (OpenCV rows) or, where it drew nothing there, in the nearest texel below it within
/// kMirrorSearch texels: a water vertex hidden behind a bank (or in front of the bank at the
/// mirror's coarser resolution) sees no mirrored geometry, the mirrored world ending at the
/// waterline, while the bank that its triangles reflect lies just below; +inf (sky) if none.
/// `log_fn` is ln(far / near).
double EstuaryRenderer::Impl::mirrorDepth(const Eigen::Vector2d& px, double log_fn) const {
  constexpr int kMirrorSearch = 6;
  const double near_m = options.near_clip_m, far_m = options.far_clip_m;
  const int x = std::clamp(static_cast<int>(std::floor((px.x() + 0.5) * rw / cw)), 0, rw - 1);
  const int y0 = std::clamp(static_cast<int>(std::floor((ch - 0.5 - px.y()) * rh / ch)), 0, rh - 1);
  double d = 1.0;
  for (int y = y0; y >= std::max(0, y0 - kMirrorSearch) && d >= 0.99999994; --y)  // GL rows: down the image
    d = refl_depth[static_cast<std::size_t>(y) * static_cast<std::size_t>(rw) + static_cast<std::size_t>(x)];
  if (d >= 0.99999994) return std::numeric_limits<double>::infinity();
  return options.depth_mode != DepthMode::kStandard ? near_m * std::exp(d * log_fn)
                                                       : 2.0 * far_m * near_m / (2.0 * far_m - 2.0 * (far_m - near_m) * d);
}

/// Where the water vertex v looks up the mirror pass's image: an offset in canvas units (GL
/// rows) from the flat-water reflection, for a facet whose reflected ray is `refl`.
Eigen::Vector2d EstuaryRenderer::Impl::reflectionOffset(const Eigen::Vector3d& v, const Eigen::Vector3d& view,
                                                        const Eigen::Vector3d& refl, const Eigen::Vector3d& p,
                                                        const Eigen::Matrix3d& R_cam_world, double log_fn) const {
  // The world's mirror image is drawn where the flat-water reflection lands (the mirror
  // pass): a tilted facet turns the reflected ray, so it sees the object that the mirror
  // image shows towards the mirror of its reflected ray. An object D beyond the water
  // point (along the ray) moves by that angle x D / (d_cam + D), d_cam the camera's
  // distance to the water point; d_cam + D is the mirror pass's depth at the vertex's
  // pixel (both along the same ray, so the ratio of optical-axis depths). The sky takes
  // the whole angle; an object standing in the water keeps its reflection touching it.
  // A ray reflected below the horizontal would meet the water again (the back of the
  // next wave, which hides such facets from a camera at grazing angles): clamped to the
  // horizontal it sees the foot of the object, the edge of its mirror image.
  const Eigen::Vector3d m_refl(refl.x(), refl.y(), -std::max(refl.z(), 0.0));
  Eigen::Vector2d d = options.reflection_distortion * (canvasPixel(R_cam_world * m_refl) - canvasPixel(R_cam_world * view));
  const Eigen::Vector3d v_cam = R_cam_world * (v - p);
  if (v_cam.z() > options.near_clip_m) {
    const double z_mirror = mirrorDepth(canvasPixel(v_cam), log_fn);
    if (std::isfinite(z_mirror)) d *= std::clamp(1.0 - v_cam.z() / z_mirror, 0.0, 1.0);
  }
  return d;
}

/// The water's colour at a vertex: the sky in the reflected ray (clamped above the horizon),
/// Fresnel-weighted (Schlick, n_water = 1.33 -> F0 = 0.02) over the water body's colour. RGB.
Eigen::Vector3f EstuaryRenderer::Impl::waterColour(const Eigen::Vector3d& view, const Eigen::Vector3d& n,
                                                   Eigen::Vector3d refl) const {
  if (refl.z() < 0.01) refl.z() = 0.01;
  const double cos_i = std::clamp(-view.dot(n), 0.0, 1.0);
  const float F = static_cast<float>(0.02 + 0.98 * std::pow(1.0 - cos_i, 5.0));
  const Eigen::Vector3f sky = sampleSky(sky_bgr, refl.normalized());  // BGR
  const Eigen::Vector3f body = kWaterBody;
  return F * Eigen::Vector3f(sky.z(), sky.y(), sky.x()) * 0.9f + (1.0f - F) * body;
}

void EstuaryRenderer::updateWater(Impl& I, const Eigen::Isometry3d& T_world_cam, double t_s) {
  const SceneOptions& o = I.options;
  const Eigen::Matrix3d R = T_world_cam.linear();
  const Eigen::Matrix3d R_cam_world = R.transpose();
  const Eigen::Vector3d p = T_world_cam.translation();
  // Sectors span the view's azimuth (the optical axis projected on the horizontal) +- the
  // canvas half-diagonal, plus a margin for roll.
  const Eigen::Vector3d axis = R.col(2);
  const double yaw = std::atan2(axis.y(), axis.x());
  const double half = std::min(std::numbers::pi, std::atan(0.5 * std::hypot(I.cw, I.ch) / std::min(I.cfx, I.cfy)) + 0.35);
  // Snap the grid's origin and heading so that a still camera samples the same points.
  const double snap = 0.25, yaw_snap = 2.0 * half / I.sectors;
  const double ox = std::round(p.x() / snap) * snap, oy = std::round(p.y() / snap) * snap;
  const double yaw_q = std::round(yaw / yaw_snap) * yaw_snap;
  const int rings = static_cast<int>(I.ring_r.size()), ns = I.sectors + 1;
  auto* pts = static_cast<float*>(I.water->GetPoints()->GetData()->GetVoidPointer(0));
  auto* nrm = static_cast<float*>(I.water->GetPointData()->GetNormals()->GetVoidPointer(0));
  auto* col = static_cast<unsigned char*>(I.water->GetPointData()->GetScalars()->GetVoidPointer(0));
  vtkDataArray* tcoords = I.water->GetPointData()->GetTCoords();
  auto* tc = tcoords ? static_cast<float*>(tcoords->GetVoidPointer(0)) : nullptr;
  const double log_fn = std::log(o.far_clip_m / o.near_clip_m);
  cv::parallel_for_(cv::Range(0, rings), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      const double r = I.ring_r[static_cast<std::size_t>(i)];
      for (int j = 0; j < ns; ++j) {
        const double th = yaw_q - half - yaw_snap + (2.0 * half + 2.0 * yaw_snap) * j / (ns - 1);
        const double x = ox + r * std::cos(th), y = oy + r * std::sin(th);
        double z = 0.0;
        Eigen::Vector3d n(0, 0, 1);
        Eigen::Vector2d disp(0, 0);
        if (I.surface && r <= o.water_wave_range_m) {
          const sim::WaveSample s = I.surface(x, y, t_s);
          z = s.height_m;
          disp = s.displacement_m;
          n = Eigen::Vector3d(-s.slope.x(), -s.slope.y(), 1.0).normalized();
        }
        const Eigen::Vector3d v(x + disp.x(), y + disp.y(), z);
        const std::size_t k = static_cast<std::size_t>(i * ns + j);
        pts[3 * k] = static_cast<float>(v.x());
        pts[3 * k + 1] = static_cast<float>(v.y());
        pts[3 * k + 2] = static_cast<float>(v.z());
        nrm[3 * k] = static_cast<float>(n.x());
        nrm[3 * k + 1] = static_cast<float>(n.y());
        nrm[3 * k + 2] = static_cast<float>(n.z());
        // Sky reflection, Fresnel-weighted (Schlick, n_water = 1.33 -> F0 = 0.02).
        const Eigen::Vector3d view = (v - p).normalized();
        Eigen::Vector3d refl = view - 2.0 * view.dot(n) * n;
        if (tc) {
          const Eigen::Vector2d d = I.reflectionOffset(v, view, refl, p, R_cam_world, log_fn);
          tc[2 * k] = static_cast<float>(std::clamp(d.x() / I.cw, -0.2, 0.2));
          tc[2 * k + 1] = static_cast<float>(std::clamp(-d.y() / I.ch, -0.2, 0.2));
        }
        const Eigen::Vector3f rgb = I.waterColour(view, n, refl);
        for (int c = 0; c < 3; ++c) col[3 * k + static_cast<std::size_t>(c)] = static_cast<unsigned char>(std::clamp(rgb[c] * 255.0f, 0.0f, 255.0f));
      }
    }
  });
  I.water->GetPoints()->Modified();
  I.water->GetPointData()->GetNormals()->Modified();
  I.water->GetPointData()->GetScalars()->Modified();
  if (tcoords) tcoords->Modified();
  I.water->Modified();
}

void EstuaryRenderer::postProcess(const cv::Mat& rgba, const cv::Mat& zraw, RenderedFrame& out, bool grey) const {
  const Impl& I = *base_;  // the warp maps and options, the same in every copy of the scene
  const SceneOptions& o = I.options;
  cv::Mat warped, zwarp, alpha, awarp;
  cv::remap(rgba, warped, I.lin_xy, I.lin_w, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::remap(zraw, zwarp, I.nn_xy, cv::noArray(), cv::INTER_NEAREST, cv::BORDER_REPLICATE);
  cv::extractChannel(rgba, alpha, 3);
  cv::remap(alpha, awarp, I.nn_xy, cv::noArray(), cv::INTER_NEAREST, cv::BORDER_REPLICATE);
  cv::cvtColor(warped, out.bgr, cv::COLOR_RGBA2BGR);
  if (grey) cv::cvtColor(out.bgr, out.grey, cv::COLOR_BGR2GRAY);
  const double n = o.near_clip_m, f = o.far_clip_m;
  cv::Mat sky;
  cv::compare(zwarp, 0.99999994, sky, cv::CMP_GE);
  if (o.depth_mode != DepthMode::kStandard) {
    // Inverse of the shader's d = ln(z/near)/ln(far/near).
    cv::Mat e;
    zwarp.convertTo(e, CV_32F, std::log(f / n));
    cv::exp(e, out.depth_m);
    out.depth_m.convertTo(out.depth_m, CV_32F, n);
  } else {
    // Inverse of OpenGL's window depth d = (z_ndc + 1)/2, z_ndc = (f+n)/(f-n) - 2fn/((f-n) z):
    // z = 2fn / (2f - 2(f-n) d).
    cv::Mat den;
    zwarp.convertTo(den, CV_32F, -2.0 * (f - n), 2.0 * f);
    cv::divide(2.0 * f * n, den, out.depth_m);
  }
  out.depth_m.setTo(std::numeric_limits<float>::infinity(), sky);
  // Labels: alpha = class * kLabelStep (rounded), 0 where only sky.
  awarp.convertTo(out.labels, CV_8U, 1.0 / kLabelStep, 0.0);
  out.labels.setTo(kLabelSky, sky);
}

int countCorners(const cv::Mat& grey) {
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(grey, corners, 1000, 0.01, 8.0);
  return static_cast<int>(corners.size());
}

MapImage renderMap(const Estuary& estuary, int width_px, double margin_m) {
  if (width_px < 16 || width_px > 8192) throw std::invalid_argument("renderMap: width_px must be in 16..8192");
  if (estuary.route_m.empty()) throw std::invalid_argument("renderMap: the estuary has no route");
  MapImage out;
  for (const auto& p : estuary.route_m) out.extent_m.extend(p);
  out.extent_m.min() -= Eigen::Vector2d::Constant(margin_m);
  out.extent_m.max() += Eigen::Vector2d::Constant(margin_m);
  const Eigen::Vector2d size = out.extent_m.sizes();
  out.metres_per_px = size.x() / width_px;
  const int height_px = std::max(16, static_cast<int>(std::ceil(size.y() / out.metres_per_px)));
  out.extent_m.max().y() = out.extent_m.min().y() + height_px * out.metres_per_px;

  OffscreenContext ctx(width_px, height_px);
  vtkNew<vtkGenericOpenGLRenderWindow> window;
  configureWindow(window, width_px, height_px);
  vtkNew<vtkRenderer> renderer;
  window->AddRenderer(renderer);
  renderer->AutomaticLightCreationOff();
  const Eigen::Vector3d sun = sunDirection(estuary.options);
  vtkNew<vtkLight> light;
  light->SetLightTypeToSceneLight();
  light->SetPositional(false);
  light->SetPosition(sun.x() * 1e4, sun.y() * 1e4, sun.z() * 1e4);
  light->SetFocalPoint(0, 0, 0);
  renderer->AddLight(light);
  renderer->SetBackground(0.17, 0.24, 0.24);  // water
  ShaderSetup plain;
  plain.depth_mode = DepthMode::kStandard;
  plain.haze_visibility_m = 0.0;
  const auto actors = buildActors(estuary, plain, renderer);
  (void)actors;
  const Eigen::Vector2d c = out.extent_m.center();
  vtkCamera* cam = renderer->GetActiveCamera();
  cam->ParallelProjectionOn();
  cam->SetPosition(c.x(), c.y(), 3000.0);
  cam->SetFocalPoint(c.x(), c.y(), 0.0);
  cam->SetViewUp(0, 1, 0);
  cam->SetParallelScale(0.5 * height_px * out.metres_per_px);
  cam->SetClippingRange(100.0, 3500.0);
  window->Render();
  glFinish();
  cv::Mat rgba(height_px, width_px, CV_8UC4);
  readDrawn(window, width_px, height_px, rgba.ptr<std::uint8_t>(), nullptr);
  cv::Mat flipped;
  cv::flip(rgba, flipped, 0);
  cv::cvtColor(flipped, out.bgr, cv::COLOR_RGBA2BGR);
  // The route, in world -> pixel: col = (x - x_min)/mpp - 0.5, row = (y_max - y)/mpp - 0.5.
  std::vector<cv::Point> pts;
  for (const auto& p : estuary.route_m)
    pts.emplace_back(static_cast<int>(std::lround((p.x() - out.extent_m.min().x()) / out.metres_per_px - 0.5)),
                     static_cast<int>(std::lround((out.extent_m.max().y() - p.y()) / out.metres_per_px - 0.5)));
  cv::polylines(out.bgr, pts, false, cv::Scalar(0, 210, 255), 2, cv::LINE_AA);
  if (!pts.empty()) cv::circle(out.bgr, pts.front(), 5, cv::Scalar(0, 255, 0), cv::FILLED, cv::LINE_AA);
  return out;
}

}  // namespace tamar::scenes
