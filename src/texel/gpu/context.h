#pragma once
// OpenGL 4.5 core contexts: headless through EGL (Mesa surfaceless here; on a machine with a
// GPU driver the EGL devices are enumerated and a hardware device preferred over one marked
// EGL_MESA_device_software), or a GLFW window (the viewer). GL entry points come from libepoxy.
#include <memory>
#include <string>

namespace texel::gpu {

struct ContextInfo {
  std::string vendor, renderer, version;
  std::string egl_device;  // how the device was chosen ("hardware device 0", "surfaceless", ...)
};

class Context {
 public:
  virtual ~Context() = default;
  virtual void make_current() = 0;
  const ContextInfo& info() const { return info_; }

 protected:
  ContextInfo info_;
};

// A headless context. TEXEL_EGL_DEVICE=software|hardware|surfaceless|<index> overrides the choice.
// Throws texel::Error when no OpenGL 4.5 context can be had.
std::unique_ptr<Context> create_headless_context();

// Reads GL strings into ContextInfo and enables debug output in debug builds.
void init_gl_state(ContextInfo& info);

// llvmpipe frees its per-frame memory and glibc's trimming then doubles frame times:
// called at the start of every command that renders.
void tune_allocator_for_rendering();

// Throws texel::Error on a pending GL error (with what was being done); GL_OUT_OF_MEMORY as
// texel::DoesNotFit.
void check_gl(const char* what);

}  // namespace texel::gpu
