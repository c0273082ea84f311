// EGL only: this file must not include libepoxy's GL header (the two declare the same
// Khronos types), and the GL code never includes EGL.
#include "render/gl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <vector>

namespace ptm {
namespace {

std::mutex g_mutex;
std::map<EGLDisplay, int> g_live_contexts;  // Per display; a display is terminated at zero.

bool HasExtension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const size_t n = std::strlen(name);
  for (const char* p = std::strstr(list, name); p != nullptr; p = std::strstr(p + n, name))
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

std::string EglFailure(const std::string& step) {
  char code[16];
  std::snprintf(code, sizeof(code), "0x%04x", static_cast<unsigned>(eglGetError()));
  return step + " failed (EGL error " + code + ")";
}

// An initialised display, or EGL_NO_DISPLAY with *problem set.
EGLDisplay InitialiseDisplay(EGLDisplay display, const std::string& what, std::string* problem) {
  EGLint major = 0, minor = 0;
  if (display == EGL_NO_DISPLAY)
    *problem = EglFailure("eglGetPlatformDisplay(" + what + ")");
  else if (!eglInitialize(display, &major, &minor))
    *problem = EglFailure("eglInitialize(" + what + ")");
  else
    return display;
  return EGL_NO_DISPLAY;
}

EGLDisplay SurfacelessDisplay(std::string* problem) {
  if (!HasExtension(eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS),
                    "EGL_MESA_platform_surfaceless")) {
    *problem = "EGL lacks EGL_MESA_platform_surfaceless (Mesa's headless platform)";
    return EGL_NO_DISPLAY;
  }
  return InitialiseDisplay(
      eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr),
      "surfaceless", problem);
}

// The first EGL device (hardware unless allowed otherwise), its index in *index.
EGLDisplay DeviceDisplay(bool allow_software, int* index, std::string* problem) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  auto device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
      eglGetProcAddress("eglQueryDeviceStringEXT"));
  EGLint count = 0;
  if (!HasExtension(client, "EGL_EXT_platform_device") || query_devices == nullptr ||
      device_string == nullptr || !query_devices(0, nullptr, &count)) {
    *problem = "EGL lacks EGL_EXT_platform_device";
    return EGL_NO_DISPLAY;
  }
  std::vector<EGLDeviceEXT> devices(static_cast<size_t>(count));
  query_devices(count, devices.data(), &count);
  for (EGLint i = 0; i < count; ++i) {
    if (!allow_software &&
        HasExtension(device_string(devices[i], EGL_EXTENSIONS), "EGL_MESA_device_software"))
      continue;
    *index = static_cast<int>(i);
    return InitialiseDisplay(eglGetPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr),
                             "device " + std::to_string(i), problem);
  }
  *problem = allow_software ? "no EGL device" : "no hardware EGL device";
  return EGL_NO_DISPLAY;
}

// A current GL 3.3 core context without a surface on `display`, or EGL_NO_CONTEXT with
// *problem set.
EGLContext CreateContext(EGLDisplay display, std::string* problem) {
  const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
  if (!HasExtension(extensions, "EGL_KHR_surfaceless_context")) {
    *problem = "EGL lacks EGL_KHR_surfaceless_context";
    return EGL_NO_CONTEXT;
  }
  if (!eglBindAPI(EGL_OPENGL_API)) {
    *problem = EglFailure("eglBindAPI(OpenGL)");
    return EGL_NO_CONTEXT;
  }
  EGLConfig config = EGL_NO_CONFIG_KHR;
  if (!HasExtension(extensions, "EGL_KHR_no_config_context") &&
      !HasExtension(extensions, "EGL_MESA_configless_context")) {
    const EGLint wanted[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                             EGL_NONE};
    EGLint n = 0;
    if (!eglChooseConfig(display, wanted, &config, 1, &n) || n < 1) {
      *problem = "EGL offers neither configless contexts nor an OpenGL config";
      return EGL_NO_CONTEXT;
    }
  }
  const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                               3,
                               EGL_CONTEXT_MINOR_VERSION,
                               3,
                               EGL_CONTEXT_OPENGL_PROFILE_MASK,
                               EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                               EGL_NONE};
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, attributes);
  if (context == EGL_NO_CONTEXT) {
    *problem = EglFailure("eglCreateContext(GL 3.3 core)");
  } else if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    *problem = EglFailure("eglMakeCurrent(no surface)");
    eglDestroyContext(display, context);
    context = EGL_NO_CONTEXT;
  }
  return context;
}

EglPlatform FromEnvironment(EglPlatform platform) {
  const char* env = std::getenv("PTM_EGL_PLATFORM");
  if (platform != EglPlatform::kAuto || env == nullptr) return platform;
  if (std::strcmp(env, "device") == 0) return EglPlatform::kDevice;
  if (std::strcmp(env, "surfaceless") == 0) return EglPlatform::kSurfaceless;
  return platform;
}

}  // namespace

EglContext::EglContext(const EglContextOptions& options) {
  std::lock_guard<std::mutex> lock(g_mutex);
  const EglPlatform platform = FromEnvironment(options.platform);
  std::string problem, device_problem;
  if (platform != EglPlatform::kSurfaceless) {
    int index = 0;
    EGLDisplay display = DeviceDisplay(options.allow_software_device, &index, &device_problem);
    if (display != EGL_NO_DISPLAY) {
      ++g_live_contexts[display];  // Terminate it below when no context comes of it.
      context_ = CreateContext(display, &device_problem);
      display_ = display;
      platform_ = "device " + std::to_string(index);
      if (context_ != EGL_NO_CONTEXT) return;
      if (--g_live_contexts[display] == 0) eglTerminate(display), g_live_contexts.erase(display);
    }
    if (platform == EglPlatform::kDevice) throw GlError(device_problem);
  }
  EGLDisplay display = SurfacelessDisplay(&problem);
  if (display == EGL_NO_DISPLAY)
    throw GlError(problem + (device_problem.empty() ? "" : "; " + device_problem));
  ++g_live_contexts[display];
  context_ = CreateContext(display, &problem);
  display_ = display;
  platform_ = "surfaceless";
  if (context_ != EGL_NO_CONTEXT) return;
  if (--g_live_contexts[display] == 0) eglTerminate(display), g_live_contexts.erase(display);
  throw GlError(problem);
}

EglContext::~EglContext() {
  std::lock_guard<std::mutex> lock(g_mutex);
  EGLDisplay display = display_;
  if (eglGetCurrentContext() == context_)
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(display, context_);
  if (--g_live_contexts[display] == 0) eglTerminate(display), g_live_contexts.erase(display);
}

void EglContext::MakeCurrent() {
  if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
    throw GlError(EglFailure("eglMakeCurrent"));
}

std::string EglContext::Describe() const {
  const char* version = eglQueryString(display_, EGL_VERSION);
  const char* vendor = eglQueryString(display_, EGL_VENDOR);
  return std::string("EGL ") + (version ? version : "?") + " (" + (vendor ? vendor : "?") + "), " +
         platform_;
}

}  // namespace ptm
