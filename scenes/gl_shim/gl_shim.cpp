// Why this file exists (see docs/rendering.md and shared notes on headless rendering):
//
// Debian 12's VTK 9.1 is built for X11 only (no VTK_OPENGL_HAS_OSMESA, no EGL). To render with
// no display we make an OSMesa context ourselves and let VTK draw into it through
// vtkGenericOpenGLRenderWindow. Three things must then hold for VTK's GL calls to reach OSMesa:
//
//  1. libOSMesa must come before the VTK and GL libraries among an executable's DT_NEEDED entries,
//     so that OSMesa's gl* symbols win over the GLVND dispatcher (which has no current context).
//     This library is linked first by every executable (tamar_use_offscreen_gl in CMake).
//  2. VTK loads extension entry points through GLEW, which asks glXGetProcAddressARB; we export
//     our own glXGetProcAddress{,ARB} that forward to OSMesaGetProcAddress.
//  3. glewInit loads the GL functions, then fails in its GLX part with GLEW_ERROR_NO_GLX_DISPLAY
//     (4), which VTK treats as fatal. We export a glewInit that calls the real one and maps 4 to
//     GLEW_OK.
//
// It must be a SHARED library: symbols in a static library would not be pulled in, because only
// other shared libraries refer to them. Nothing else in Tamar knows about this trick.
#include <GL/osmesa.h>
#include <dlfcn.h>

using GlProc = void (*)();

extern "C" {

__attribute__((visibility("default"))) GlProc glXGetProcAddressARB(const unsigned char* name) {
  return reinterpret_cast<GlProc>(OSMesaGetProcAddress(reinterpret_cast<const char*>(name)));
}

__attribute__((visibility("default"))) GlProc glXGetProcAddress(const unsigned char* name) {
  return glXGetProcAddressARB(name);
}

__attribute__((visibility("default"))) unsigned int glewInit() {
  using GlewInitFn = unsigned int (*)();
  static GlewInitFn real = reinterpret_cast<GlewInitFn>(dlsym(RTLD_NEXT, "glewInit"));
  if (real == nullptr) return 1;  // GLEW_ERROR_NO_GL_VERSION: nothing to forward to
  const unsigned int rc = real();
  constexpr unsigned int kGlewErrorNoGlxDisplay = 4;
  return rc == kGlewErrorNoGlxDisplay ? 0u : rc;
}

}  // extern "C"
