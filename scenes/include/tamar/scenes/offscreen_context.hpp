// An OpenGL context in memory (Mesa OSMesa, llvmpipe): no display, no GPU.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace tamar::scenes {

/// llvmpipe's rasteriser threads (LP_NUM_THREADS): `threads`, or one more than the cores for 0,
/// unless the user's environment already sets LP_NUM_THREADS (kept; an earlier value of this
/// function's own is replaced). Mesa reads it when the first context is made: call this before,
/// while no other thread reads the environment (it calls setenv). With the renderer pipelined,
/// the main thread's phases (vertices, binning) leave the rasterisers idle, and an extra thread
/// fills part of it: bench_render's pipelined frames/s +1.2 to +2.8 on 2 cores, a 40 s run no
/// slower (docs/rendering.md, "Where the frame's time goes"). Returns the value in effect.
std::string configureRasteriserThreads(int threads = 0);

/// Owns one OSMesa core-profile context and its RGBA colour buffer. Not copyable.
/// Construction throws std::runtime_error with the reason when no context can be made.
class OffscreenContext {
 public:
  OffscreenContext(int width_px, int height_px);
  ~OffscreenContext();
  OffscreenContext(const OffscreenContext&) = delete;
  OffscreenContext& operator=(const OffscreenContext&) = delete;

  /// Makes this context current on the calling thread.
  void makeCurrent();

  int width() const { return width_; }
  int height() const { return height_; }
  /// RGBA8 colour buffer, bottom-up rows (OpenGL order).
  const std::vector<std::uint8_t>& rgba() const { return rgba_; }
  /// GL_VERSION and GL_RENDERER strings of the current context.
  std::string glVersion() const;
  std::string glRenderer() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int width_;
  int height_;
  std::vector<std::uint8_t> rgba_;
};

/// The result of a live check of a runtime capability.
struct CapabilityCheck {
  bool available = false;
  std::string detail;  ///< version when available, the reason when not
};

/// Makes an OSMesa context, renders a small VTK scene into it and checks the pixels are not all
/// background. Proves the whole off-screen path (context, GL dispatch, VTK) works.
CapabilityCheck probeOffscreenRendering();

/// The VTK version the scenes library is built against.
std::string vtkVersionString();

}  // namespace tamar::scenes
