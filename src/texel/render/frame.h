#pragma once
// What the passes of one frame share: render targets, the frame's uniform block, the scans
// drawn per group, and the shader variants (compiled on first use).
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "texel/gpu/gl_objects.h"
#include "texel/gpu/limits.h"
#include "texel/gpu/shader.h"
#include "texel/render/gpu_scans.h"
#include "texel/render/renderer.h"

namespace texel::render {

// Offscreen targets at the supersampled size (the geometry and accumulation passes) and at
// the output size (the resolve).
struct FrameTargets {
  int w = 0, h = 0, ss = 0;  // output size, samples per axis
  // front point + t (after the one composite pass: the shown surface's t), normal + scan, colour,
  // depth (reverse z)
  gpu::Texture g0, g1, g2, depth;
  gpu::Texture accum, accum_depth; // best: (colour, w) with depth = w; blend: (sum w c, sum w)
  gpu::Texture accum_t;  // best: the winner's z-depth; blend: sum w t (the shown surface's depth)
  gpu::Texture out_color, out_depth;
  gpu::Framebuffer geometry, color, accumulation, output;  // color: g2 alone (the colour pass)
  // The passes compositor's per-scan layers (compositor.cpp): each drawn scan's nearest
  // front-facing fragment per supersample: normal and triangle packed (RG32UI), and its own depth
  // buffer, which gives t (reverse z: scan_common.glsl depth_past_near).
  gpu::Texture layers, layers_depth;
  gpu::Framebuffer layer_fbo;
  int layer_count = 0;
  void ensure(int width, int height, int samples_per_axis);
  // Layers for up to `wanted` scans at once, at most `fit` (layers_that_fit, once per frame);
  // returns how many there are (at least 1).
  int ensure_layers(int wanted, int fit);
  // How many layers budget_mib allows at the current size (at least 1)...
  int layers_that_fit(double budget_mib) const { return layers_that_fit(w, h, ss, budget_mib, layer_count); }
  // ...or at width x height with S x S samples, while `held` layers of that size are allocated
  // (fit_layers(..., gpu::query_limits()).layers).
  static int layers_that_fit(int width, int height, int samples_per_axis, double budget_mib, int held = 0);
  // What layers_that_fit decides, and whether even one layer fits (info --gpu tells the two apart).
  struct LayerFit {
    int layers = 1;  // what the renderer takes: at least 1 (a batch of one), at most the array-layer limit
    bool one_fits = true;  // one layer is within budget_mib, three quarters of the free memory and the texture cap
    const char* limited_by = nullptr;  // when not: "layer_budget", "free_memory" or "texture_size" (the first met)
  };
  // The same from limits already queried (their free_bytes: the memory free now).
  static LayerFit fit_layers(int width, int height, int samples_per_axis, double budget_mib, int held,
                             const gpu::Limits& limits);
  // Bytes per supersample and layer: the RG32UI colour and the DEPTH32F depth.
  static constexpr int kLayerColorBytes = 8, kLayerBytes = kLayerColorBytes + 4;
  // What the targets (ensure) and one layer take at width x height with S x S samples.
  static int64_t target_bytes(int width, int height, int samples_per_axis);
  static int64_t bytes_per_layer(int width, int height, int samples_per_axis) {
    return int64_t{width} * samples_per_axis * height * samples_per_axis * kLayerBytes;
  }
  // What the layers held take.
  size_t layer_bytes() const { return size_t(layer_count) * size_t(bytes_per_layer(w, h, ss)); }
};

// std140 mirror of the Frame block in scan_common.glsl.
struct FrameUniforms {
  float clip_from_world[16], view_from_world[16];
  float eye[4], view[4], rel_exp[4], rel_tau[4], background[4];
  float depth[4];        // near, far - near, near (far - near), 0 (scan_select.h depth_range)
  float lens[4];         // clip_from_camera's (0,0), (1,1), (0,2), (1,2) at the supersampled size
  float origin_view[4];  // the render origin in camera axes, x and y, and -near - its z; 0
};
static_assert(sizeof(FrameUniforms) == 2 * 64 + 8 * 16, "the Frame block: 2 mat4 and 8 vec4, no padding");

// A drawn scan's commands in the frame's indirect buffer: its triangles with a_t = 1 (part 0) and
// the rest (part 1; TileSlice).
struct ScanCommands {
  int first[2] = {0, 0}, count[2] = {0, 0};
};

struct GroupDraw {
  const ScanGroup* group = nullptr;
  int offset = 0, count = 0;  // slice of the draw list
  int first_command = 0, commands = 0;  // its scans' commands in the frame's indirect buffer
  int ones_commands = 0;  // of them the first, every scan's a_t = 1 part; then every scan's rest
  std::vector<ScanCommands> scan_commands;  // per drawn scan (draw-list order)
};

// glMultiDrawElementsIndirect's command: one per run of neighbouring tiles in view of a drawn
// scan, baseInstance = the run's first tile's attribute row (TileSlice::instance).
struct DrawElementsCommand {
  GLuint count, instance_count, first_index;
  GLint base_vertex;
  GLuint base_instance;
};
static_assert(sizeof(DrawElementsCommand) == 20);

class Shaders {
 public:
  // The program of these files and defines, compiled once.
  const gpu::Program& get(const std::vector<std::string>& files, const std::vector<std::string>& defines = {});
  // Defines every program gets (set before the first get).
  void set_common_defines(std::vector<std::string> defines) { common_ = std::move(defines); }

 private:
  std::map<std::string, std::unique_ptr<gpu::Program>> cache_;
  std::vector<std::string> common_;
};

struct Frame {
  const GpuScans& scans;
  Shaders& shaders;
  FrameTargets& targets;
  const RenderOptions& opts;
  std::vector<GroupDraw> draws;
  GLuint vao = 0;       // empty (full-screen passes)
  GLuint commands = 0;  // the draws' DrawElementsCommands (bound as GL_DRAW_INDIRECT_BUFFER)
  FrameStats* stats = nullptr;  // what the frame did (compositors add theirs)
  bool layers_drawn = false;  // every drawn scan is in its layer (draw-list index), the front made from them
  int layers_fit = 1;  // best / blend: FrameTargets::layers_that_fit for this frame (queried once)
};

// The scan geometry program (vertex + fragment; the discontinuity test ran at upload) for a pass.
const gpu::Program& scan_program(Shaders& shaders, const std::string& pass_define,
                                 const std::vector<std::string>& extra = {});
// One multi-draw of a group's scans' surviving triangles with `program` (its textures bound), a
// program that does not read a_t.
void draw_group(const Frame& f, const gpu::Program& program, const GroupDraw& d);
// The same with the scan program of pass_define and extra defines, which reads a_t: the triangles
// with a_t = 1 with its A_T_ONE variant (no gl_PrimitiveID: on llvmpipe a fragment shader that
// reads it cost the passes layer draw about 280 ms of a 10-scan room frame, 6 M triangles), then
// the rest with the a_t buffer.
void draw_group_a_t(const Frame& f, const std::string& pass_define, const std::vector<std::string>& extra,
                    const GroupDraw& d);
// The same for the commands [first, first + count) of the frame's indirect buffer (one scan's:
// GroupDraw::scan_commands), with the group's textures and `program` already bound.
void draw_commands(const Frame& f, const GroupDraw& d, int first, int count);

}  // namespace texel::render
