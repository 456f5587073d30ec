#include "texel/gpu/limits.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include <epoxy/gl.h>
#include <fmt/format.h>

#include "texel/core/error.h"
#include "texel/gpu/context.h"

namespace texel::gpu {

namespace {

// Extension enums (not all in epoxy's core headers).
constexpr GLenum kNvxTotal = 0x9048;       // GPU_MEMORY_INFO_TOTAL_AVAILABLE_MEMORY_NVX, KiB
constexpr GLenum kNvxAvailable = 0x9049;   // GPU_MEMORY_INFO_CURRENT_AVAILABLE_VIDMEM_NVX, KiB
constexpr GLenum kAtiTextureFree = 0x87FC; // TEXTURE_FREE_MEMORY_ATI, KiB (first of four)

constexpr double kMiB = 1024.0 * 1024.0;

// MemAvailable of /proc/meminfo (what the kernel can give without swapping), when readable.
std::optional<int64_t> host_available_bytes() {
  std::ifstream f("/proc/meminfo");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("MemAvailable:", 0) != 0) continue;
    std::istringstream in(line.substr(13));
    int64_t kib = 0;
    if (in >> kib && kib > 0) return kib * 1024;
  }
  return std::nullopt;
}

bool software_renderer() {
  const auto* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  return r && (std::strstr(r, "llvmpipe") || std::strstr(r, "softpipe") || std::strstr(r, "swrast"));
}

}  // namespace

Limits query_limits() {
  Limits l;
  GLint v = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &v);
  l.max_texture_size = v;
  glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &v);
  l.max_array_layers = v;
  GLint64 v64 = 0;
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &v64);
  l.max_ssbo_bytes = v64;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &v);
  l.max_renderbuffer_size = v;
  glGetInteger64v(GL_MAX_TEXTURE_BUFFER_SIZE, &v64);
  l.max_texture_buffer_texels = v64;
  if (epoxy_has_gl_extension("GL_NVX_gpu_memory_info")) {
    GLint total = 0, avail = 0;
    glGetIntegerv(kNvxTotal, &total);
    glGetIntegerv(kNvxAvailable, &avail);
    l.total_bytes = int64_t{total} * 1024;
    l.free_bytes = int64_t{avail} * 1024;
  } else if (epoxy_has_gl_extension("GL_ATI_meminfo")) {
    GLint free4[4] = {0, 0, 0, 0};
    glGetIntegerv(kAtiTextureFree, free4);
    l.free_bytes = int64_t{free4[0]} * 1024;
  } else if (software_renderer()) {
    l.free_bytes = host_available_bytes();
    l.host_memory = l.free_bytes.has_value();
  }
  while (glGetError() != GL_NO_ERROR) {
  }
  if (const char* cap = std::getenv("TEXEL_GPU_MEMORY_MIB")) {
    char* end = nullptr;
    const double mib = std::strtod(cap, &end);
    if (end == cap || *end != '\0' || !(mib >= 0))
      throw Error(fmt::format("TEXEL_GPU_MEMORY_MIB: '{}' is not a number of MiB", cap));
    // Beyond 2^43 MiB the bytes overflow an int64: such a cap caps nothing.
    const auto bytes = mib * kMiB >= 9e18 ? std::numeric_limits<int64_t>::max() : static_cast<int64_t>(mib * kMiB);
    l.free_bytes = l.free_bytes ? std::min(*l.free_bytes, bytes) : bytes;
  }
  return l;
}

nlohmann::json to_json(const Limits& l) {
  nlohmann::json j{{"max_texture_size", l.max_texture_size},
                   {"max_array_layers", l.max_array_layers},
                   {"max_ssbo_bytes", l.max_ssbo_bytes},
                   {"max_renderbuffer_size", l.max_renderbuffer_size},
                   {"max_texture_buffer_texels", l.max_texture_buffer_texels}};
  j["total_bytes"] = l.total_bytes ? nlohmann::json(*l.total_bytes) : nlohmann::json(nullptr);
  j["free_bytes"] = l.free_bytes ? nlohmann::json(*l.free_bytes) : nlohmann::json(nullptr);
  j["host_memory"] = l.host_memory;
  return j;
}

void check_fits(int64_t bytes, const char* what) {
  const Limits l = query_limits();
  if (l.free_bytes && bytes > *l.free_bytes)
    throw DoesNotFit(fmt::format("{} needs {:.0f} MiB but the {} has {:.0f} MiB free", what, bytes / kMiB,
                            l.host_memory ? "host (software renderer)" : "GPU", *l.free_bytes / kMiB));
}

bool texture_fits(unsigned internal_format, int w, int h, int layers, int levels) {
  check_gl("before a proxy texture query");  // the query clears errors: report earlier ones first
  // Immutable storage on a proxy target allocates nothing; on failure the proxy's size reads 0.
  const GLenum target = layers > 1 ? GL_PROXY_TEXTURE_2D_ARRAY : GL_PROXY_TEXTURE_2D;
  if (layers > 1) glTexStorage3D(target, levels, internal_format, w, h, layers);
  else glTexStorage2D(target, levels, internal_format, w, h);
  GLint got = 0;
  glGetTexLevelParameteriv(target, 0, GL_TEXTURE_WIDTH, &got);
  while (glGetError() != GL_NO_ERROR) {  // a size beyond GL_MAX_TEXTURE_SIZE is an error, not a 0
  }
  return got == w;
}

}  // namespace texel::gpu
