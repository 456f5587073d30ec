#pragma once
// What the current GL context can hold: the limits texel's uploads and fragment lists must fit,
// and the free device memory where the driver reports it (GL_NVX_gpu_memory_info on NVIDIA,
// GL_ATI_meminfo on AMD; on a software renderer such as llvmpipe, the host's MemAvailable).
#include <cstdint>
#include <optional>

#include <nlohmann/json.hpp>

namespace texel::gpu {

struct Limits {
  int max_texture_size = 0;
  int max_array_layers = 0;
  int64_t max_ssbo_bytes = 0;         // GL_MAX_SHADER_STORAGE_BLOCK_SIZE
  int64_t max_renderbuffer_size = 0;
  int64_t max_texture_buffer_texels = 0;  // GL_MAX_TEXTURE_BUFFER_SIZE
  std::optional<int64_t> total_bytes;  // device memory, where reported
  std::optional<int64_t> free_bytes;   // free device memory now, where reported
  // A software rasteriser (llvmpipe, softpipe) reports no device memory: its textures and
  // buffers are host memory, so free_bytes is the host's MemAvailable (/proc/meminfo).
  bool host_memory = false;
};

// Reads the limits of the current context. TEXEL_GPU_MEMORY_MIB=N caps the free memory at N MiB
// (for drivers that report none, llvmpipe among them, and to keep texel within a budget).
Limits query_limits();

nlohmann::json to_json(const Limits& l);

// Throws texel::DoesNotFit "<what> needs N MiB but the GPU has M MiB free" when the driver reports
// free memory and `bytes` exceeds it.
void check_fits(int64_t bytes, const char* what);

// Whether the driver creates a w x h 2D texture (layers > 1: a 2D array) of this internal format
// (GL_RGBA32F, ...) and mip levels, by a proxy query, which allocates nothing: llvmpipe refuses
// one beyond its per-resource limit (Mesa 22.3: 2 GiB, mip levels included) even when the host
// has the memory, and would otherwise fail only at the allocation, after a long wait.
bool texture_fits(unsigned internal_format, int w, int h, int layers = 1, int levels = 1);

}  // namespace texel::gpu
