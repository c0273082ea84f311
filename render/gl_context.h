// Headless OpenGL: an EGL context with no surface (GL 3.3 core) that needs no X server, on
// Mesa's surfaceless platform (EGL_PLATFORM_SURFACELESS_MESA: llvmpipe here, or the GPU of a
// Mesa driver) or on an EGL device (EGL_EXT_platform_device: how NVIDIA's driver offers its
// GPUs headless). The GL renderer draws into its own float framebuffer, so the context never
// needs a default framebuffer.
#pragma once

#include <memory>
#include <string>

#include "capture/base/error.h"

namespace ptm {

// No usable GL: no EGL display or context, a missing extension, a shader that does not
// compile, a model too large for the textures. Exit code 2 (the GPU is a missing input).
class GlError : public Error {
 public:
  // Limits the machine cannot meet (texture size, GPU memory) exit with kExitResources.
  explicit GlError(const std::string& message, ExitCode code = kExitBadInput) : Error(code, "GL: " + message) {}
};

enum class EglPlatform {
  kAuto,         // A hardware EGL device when one works, else Mesa surfaceless; PTM_EGL_PLATFORM
                 // (device | surfaceless) in the environment overrides.
  kDevice,       // The first EGL device (EGL_EXT_platform_device).
  kSurfaceless,  // EGL_PLATFORM_SURFACELESS_MESA.
};

struct EglContextOptions {
  EglPlatform platform = EglPlatform::kAuto;  // Where the context comes from.
  bool allow_software_device = false;         // kDevice may take Mesa's software device.
};

// One GL 3.3 core context, current on the creating thread from construction on. Contexts may
// coexist; an EGL display is terminated when the last context on it is destroyed. Configless
// (EGL_KHR_no_config_context) where offered, else with a pbuffer-capable config.
class EglContext {
 public:
  // Throws GlError saying which step failed (display, initialise, extension, context).
  explicit EglContext(const EglContextOptions& options = {});
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  void MakeCurrent();  // Makes this context current on the calling thread.
  // "EGL 1.5 (Mesa Project), surfaceless": version, vendor, platform.
  std::string Describe() const;

 private:
  std::string platform_;     // "surfaceless" or "device N".
  void* display_ = nullptr;  // EGLDisplay, kept opaque so this header needs no EGL headers.
  void* context_ = nullptr;  // EGLContext.
};

}  // namespace ptm
