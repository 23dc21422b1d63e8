#include "tamar/scenes/offscreen_context.hpp"

#include <GL/osmesa.h>
#include <vtkActor.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkNew.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkSphereSource.h>
#include <vtkVersion.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <thread>

namespace tamar::scenes {

namespace {
bool rasteriser_threads_ours = false;  ///< LP_NUM_THREADS was set by configureRasteriserThreads
}  // namespace

std::string configureRasteriserThreads(int threads) {
  const char* set = std::getenv("LP_NUM_THREADS");
  if (set != nullptr && *set != '\0' && !rasteriser_threads_ours) return set;  // the user's
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const unsigned n = threads > 0 ? static_cast<unsigned>(threads) : cores + 1;
  const std::string value = std::to_string(n);  // Mesa clamps it to llvmpipe's own maximum
  ::setenv("LP_NUM_THREADS", value.c_str(), 1);
  rasteriser_threads_ours = true;
  return value;
}

struct OffscreenContext::Impl {
  OSMesaContext ctx = nullptr;
};

OffscreenContext::OffscreenContext(int width_px, int height_px)
    : impl_(std::make_unique<Impl>()), width_(width_px), height_(height_px) {
  if (width_px <= 0 || height_px <= 0 || width_px > 8192 || height_px > 8192)
    throw std::invalid_argument("OffscreenContext: size must be in 1..8192 pixels");
  const int attribs[] = {OSMESA_FORMAT,  OSMESA_RGBA, OSMESA_DEPTH_BITS,   24,
                         OSMESA_STENCIL_BITS, 0, OSMESA_ACCUM_BITS, 0,
                         OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                         OSMESA_CONTEXT_MINOR_VERSION, 2, 0};
  impl_->ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (impl_->ctx == nullptr)
    throw std::runtime_error("OSMesaCreateContextAttribs failed (no OpenGL 3.2 core context from Mesa)");
  rgba_.assign(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) * 4, 0);
  makeCurrent();
}

OffscreenContext::~OffscreenContext() {
  if (impl_ && impl_->ctx != nullptr) OSMesaDestroyContext(impl_->ctx);
}

void OffscreenContext::makeCurrent() {
  if (!OSMesaMakeCurrent(impl_->ctx, rgba_.data(), GL_UNSIGNED_BYTE, width_, height_))
    throw std::runtime_error("OSMesaMakeCurrent failed");
}

std::string OffscreenContext::glVersion() const {
  const auto* s = glGetString(GL_VERSION);
  return s ? reinterpret_cast<const char*>(s) : "unknown";
}

std::string OffscreenContext::glRenderer() const {
  const auto* s = glGetString(GL_RENDERER);
  return s ? reinterpret_cast<const char*>(s) : "unknown";
}

CapabilityCheck probeOffscreenRendering() {
  CapabilityCheck out;
  try {
    constexpr int kW = 64, kH = 48;
    OffscreenContext ctx(kW, kH);
    vtkNew<vtkGenericOpenGLRenderWindow> window;
    window->SetSize(kW, kH);
    window->SetReadyForRendering(true);
    window->SetIsCurrent(true);
    window->SetSupportsOpenGL(true);
    vtkNew<vtkRenderer> renderer;
    renderer->SetBackground(0.0, 0.0, 0.0);
    vtkNew<vtkSphereSource> sphere;
    vtkNew<vtkPolyDataMapper> mapper;
    mapper->SetInputConnection(sphere->GetOutputPort());
    vtkNew<vtkActor> actor;
    actor->SetMapper(mapper);
    actor->GetProperty()->SetColor(1.0, 1.0, 1.0);
    actor->GetProperty()->SetAmbient(1.0);
    renderer->AddActor(actor);
    window->AddRenderer(renderer);
    window->Render();
    glFinish();
    int lit = 0;
    const auto& px = ctx.rgba();
    for (std::size_t i = 0; i < px.size(); i += 4)
      if (px[i] > 64) ++lit;
    if (lit < kW * kH / 20) {
      out.detail = "OSMesa context made (" + ctx.glVersion() + ") but VTK drew nothing (" +
                   std::to_string(lit) + " lit pixels): GL calls are not reaching OSMesa";
      return out;
    }
    out.available = true;
    out.detail = "OSMesa " + ctx.glVersion() + " on " + ctx.glRenderer() + ", VTK drew " +
                 std::to_string(lit) + " of " + std::to_string(kW * kH) + " pixels";
  } catch (const std::exception& e) {
    out.detail = e.what();
  }
  return out;
}

std::string vtkVersionString() { return vtkVersion::GetVTKVersion(); }

}  // namespace tamar::scenes
