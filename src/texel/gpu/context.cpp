#include "texel/gpu/context.h"

#include <malloc.h>

#include <charconv>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <optional>
#include <vector>

#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <spdlog/spdlog.h>

#include "texel/core/error.h"

namespace texel::gpu {

namespace {

// Contexts per initialised display. One EGLDisplay serves every context on a device in the process,
// and eglTerminate invalidates all of them, so only the last context's release terminates it (a
// second context, synth's inside a test or a command, must not break the first).
std::mutex g_displays_mutex;
std::map<EGLDisplay, int> g_display_contexts;

void retain_display(EGLDisplay display) {
  std::lock_guard<std::mutex> lock(g_displays_mutex);
  ++g_display_contexts[display];
}

// Terminates the display when no context uses it (release = one context fewer first).
void release_display(EGLDisplay display, bool release) {
  std::lock_guard<std::mutex> lock(g_displays_mutex);
  int& n = g_display_contexts[display];
  if (release && n > 0) --n;
  if (n == 0) {
    g_display_contexts.erase(display);
    eglTerminate(display);
  }
}

class EglContext final : public Context {
 public:
  EglContext(EGLDisplay display, EGLContext ctx, std::string how) : display_(display), ctx_(ctx) {
    info_.egl_device = std::move(how);
    make_current();
    init_gl_state(info_);
    retain_display(display_);
  }
  ~EglContext() override {
    // Another context of this process may be the current one: leave it bound.
    if (eglGetCurrentContext() == ctx_) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, ctx_);
    release_display(display_, true);
  }
  void make_current() override {
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_))
      throw Error(fmt::format("EGL: cannot make the context current (0x{:x})", eglGetError()));
  }

 private:
  EGLDisplay display_;
  EGLContext ctx_;
};

// Creates a GL 4.5 core context on an initialised display, or returns EGL_NO_CONTEXT.
EGLContext create_gl45(EGLDisplay display) {
  if (!eglBindAPI(EGL_OPENGL_API)) return EGL_NO_CONTEXT;
  const EGLint cfg_attrs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig cfg = nullptr;
  EGLint n = 0;
  if (!eglChooseConfig(display, cfg_attrs, &cfg, 1, &n) || n == 0) {
    const EGLint any[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    if (!eglChooseConfig(display, any, &cfg, 1, &n) || n == 0) cfg = nullptr;
  }
  const EGLint ctx_attrs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                              EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
#ifndef NDEBUG
                              EGL_CONTEXT_OPENGL_DEBUG, EGL_TRUE,
#endif
                              EGL_NONE};
  return eglCreateContext(display, cfg, EGL_NO_CONTEXT, ctx_attrs);
}

std::unique_ptr<Context> try_display(EGLDisplay display, const std::string& how) {
  if (display == EGL_NO_DISPLAY) return nullptr;
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor)) return nullptr;
  EGLContext ctx = create_gl45(display);
  if (ctx == EGL_NO_CONTEXT) {
    spdlog::debug("EGL {}: no OpenGL 4.5 core context (0x{:x})", how, eglGetError());
    release_display(display, false);
    return nullptr;
  }
  try {
    return std::make_unique<EglContext>(display, ctx, how);
  } catch (const Error& e) {
    spdlog::debug("EGL {}: {}", how, e.what());
    eglDestroyContext(display, ctx);
    release_display(display, false);
    return nullptr;
  }
}

}  // namespace

std::unique_ptr<Context> create_headless_context() {
  const char* force_c = std::getenv("TEXEL_EGL_DEVICE");
  const std::string force = force_c ? force_c : "";
  // A device index, or one of the three words; anything else is no setting.
  std::optional<size_t> index;
  if (!force.empty() && force != "software" && force != "hardware" && force != "surfaceless") {
    size_t k = 0;
    const auto [end, ec] = std::from_chars(force.data(), force.data() + force.size(), k);
    if (ec != std::errc() || end != force.data() + force.size())
      throw Error(fmt::format("TEXEL_EGL_DEVICE: '{}' is not software, hardware, surfaceless or a device index", force));
    index = k;
  }
  const bool has_client_ext = epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_enumeration") ||
                              epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_base");
  std::vector<std::pair<EGLDeviceEXT, bool>> devices;  // (device, is software)
  if (has_client_ext && force != "surfaceless") {
    EGLint n = 0;
    if (eglQueryDevicesEXT(0, nullptr, &n) && n > 0) {
      std::vector<EGLDeviceEXT> devs(static_cast<size_t>(n));
      eglQueryDevicesEXT(n, devs.data(), &n);
      for (EGLint i = 0; i < n; ++i) {
        const char* ext = eglQueryDeviceStringEXT(devs[static_cast<size_t>(i)], EGL_EXTENSIONS);
        const bool software = ext && std::strstr(ext, "EGL_MESA_device_software");
        devices.emplace_back(devs[static_cast<size_t>(i)], software);
      }
    }
  }
  // Order: hardware devices first, then software, then Mesa's surfaceless platform.
  std::vector<std::pair<EGLDeviceEXT, std::string>> order;
  for (size_t i = 0; i < devices.size(); ++i)
    if (!devices[i].second && force != "software") order.emplace_back(devices[i].first, fmt::format("hardware device {}", i));
  for (size_t i = 0; i < devices.size(); ++i)
    if (devices[i].second && force != "hardware") order.emplace_back(devices[i].first, fmt::format("software device {}", i));
  if (index) {
    if (*index >= devices.size())
      throw Error(fmt::format("TEXEL_EGL_DEVICE: there is no EGL device {} ({} enumerated)", *index, devices.size()));
    order.clear();
    order.emplace_back(devices[*index].first, fmt::format("device {}", *index));
  }
  for (auto& [dev, how] : order) {
    EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, dev, nullptr);
    if (auto ctx = try_display(d, how)) return ctx;
  }
  if (force != "hardware" && !index) {
    EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (auto ctx = try_display(d, "surfaceless")) return ctx;
  }
  throw Error("no OpenGL 4.5 core context from EGL (is Mesa's libegl-mesa0 / libgl1-mesa-dri or a GPU driver installed?)");
}

#ifndef NDEBUG
static void GLAPIENTRY debug_callback(GLenum, GLenum type, GLuint, GLenum severity, GLsizei, const GLchar* msg,
                                      const void*) {
  if (severity == GL_DEBUG_SEVERITY_NOTIFICATION) return;
  spdlog::warn("GL debug ({}): {}", type == GL_DEBUG_TYPE_ERROR ? "error" : "message", msg);
}
#endif

void init_gl_state(ContextInfo& info) {
  auto str = [](GLenum e) {
    const auto* s = reinterpret_cast<const char*>(glGetString(e));
    return std::string(s ? s : "?");
  };
  info.vendor = str(GL_VENDOR);
  info.renderer = str(GL_RENDERER);
  info.version = str(GL_VERSION);
  if (epoxy_gl_version() < 45) throw Error("OpenGL 4.5 core is required, got " + info.version);
#ifndef NDEBUG
  glEnable(GL_DEBUG_OUTPUT);
  glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
  glDebugMessageCallback(debug_callback, nullptr);
#endif
  spdlog::info("OpenGL: {} ({}, {})", info.renderer, info.version, info.egl_device);
}

void tune_allocator_for_rendering() {
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 256 << 20);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_ARENA_MAX, 1);
}

void check_gl(const char* what) {
  const GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  if (e == GL_OUT_OF_MEMORY) throw DoesNotFit(fmt::format("GPU out of memory while {}", what));
  throw Error(fmt::format("OpenGL error 0x{:x} while {}", e, what));
}

}  // namespace texel::gpu
