#include "texel/render/frame.h"

#include <algorithm>

#include <fmt/format.h>

#include "texel/core/error.h"
#include "texel/gpu/context.h"
#include "texel/gpu/limits.h"

namespace texel::render {

namespace {

gpu::Texture target(GLenum format, int w, int h) {
  gpu::Texture t = gpu::make_texture(GL_TEXTURE_2D);
  glTextureStorage2D(t.id(), 1, format, w, h);
  glTextureParameteri(t.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTextureParameteri(t.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  return t;
}

// An incomplete target after our own allocation means the driver could not allocate it (llvmpipe
// gives no GL_OUT_OF_MEMORY for huge textures): an error for the user, naming the size.
void check_complete(GLuint fbo, const char* what, const std::string& size) {
  const GLenum s = glCheckNamedFramebufferStatus(fbo, GL_FRAMEBUFFER);
  if (s != GL_FRAMEBUFFER_COMPLETE)
    throw Error(fmt::format("could not allocate the render targets for {} ({} framebuffer incomplete, 0x{:x}): "
                            "try a smaller --width/--height or fewer --samples", size, what, s));
}

}  // namespace

int64_t FrameTargets::target_bytes(int width, int height, int samples_per_axis) {
  // Bytes per supersample: g0 RGBA32F, g1 and g2 RGBA16F, depth, accum RGBA32F, accum_t R32F, accum
  // depth; per output pixel: colour, depth.
  const int64_t sw = int64_t{width} * samples_per_axis, sh = int64_t{height} * samples_per_axis;
  return sw * sh * (16 + 8 + 8 + 4 + 16 + 4 + 4) + int64_t{width} * height * (4 + 4);
}

void FrameTargets::ensure(int width, int height, int samples_per_axis) {
  if (width == w && height == h && samples_per_axis == ss) return;
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  const int sw = width * samples_per_axis, sh = height * samples_per_axis;
  if (width <= 0 || height <= 0 || sw > max_size || sh > max_size)
    throw Error(fmt::format("render size {}x{} with {}x{} samples exceeds the GPU limit {}", width, height,
                            samples_per_axis, samples_per_axis, max_size));
  const int64_t bytes = target_bytes(width, height, samples_per_axis);
  const std::string size = fmt::format("{}x{} with {}x{} samples", width, height, samples_per_axis, samples_per_axis);
  gpu::check_fits(bytes, fmt::format("render targets for {}", size).c_str());
  // The largest target per texel (RGBA32F) at the supersampled size: the rest are no bigger.
  if (!gpu::texture_fits(GL_RGBA32F, sw, sh))
    throw Error(fmt::format("render targets for {}: the GPU does not create a {}x{} RGBA32F texture ({:.0f} MiB; "
                            "llvmpipe creates none over 2 GiB): try a smaller --width/--height or fewer --samples",
                            size, sw, sh, int64_t{sw} * sh * 16 / 1048576.0));
  w = h = ss = 0;  // not valid until every target is made
  layer_count = 0;  // the layers follow the size (ensure_layers)
  layers = {};
  layers_depth = {};
  g0 = target(GL_RGBA32F, sw, sh);
  g1 = target(GL_RGBA16F, sw, sh);
  g2 = target(GL_RGBA16F, sw, sh);
  depth = target(GL_DEPTH_COMPONENT32F, sw, sh);
  accum = target(GL_RGBA32F, sw, sh);
  accum_t = target(GL_R32F, sw, sh);
  accum_depth = target(GL_DEPTH_COMPONENT32F, sw, sh);
  out_color = target(GL_RGBA8, width, height);
  out_depth = target(GL_R32F, width, height);
  geometry = gpu::make_framebuffer();
  glNamedFramebufferTexture(geometry.id(), GL_COLOR_ATTACHMENT0, g0.id(), 0);
  glNamedFramebufferTexture(geometry.id(), GL_COLOR_ATTACHMENT1, g1.id(), 0);
  glNamedFramebufferTexture(geometry.id(), GL_COLOR_ATTACHMENT2, g2.id(), 0);
  glNamedFramebufferTexture(geometry.id(), GL_DEPTH_ATTACHMENT, depth.id(), 0);
  const GLenum three[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
  glNamedFramebufferDrawBuffers(geometry.id(), 3, three);
  color = gpu::make_framebuffer();
  glNamedFramebufferTexture(color.id(), GL_COLOR_ATTACHMENT0, g2.id(), 0);
  accumulation = gpu::make_framebuffer();
  glNamedFramebufferTexture(accumulation.id(), GL_COLOR_ATTACHMENT0, accum.id(), 0);
  glNamedFramebufferTexture(accumulation.id(), GL_COLOR_ATTACHMENT1, accum_t.id(), 0);
  glNamedFramebufferDrawBuffers(accumulation.id(), 2, three);
  glNamedFramebufferTexture(accumulation.id(), GL_DEPTH_ATTACHMENT, accum_depth.id(), 0);
  output = gpu::make_framebuffer();
  glNamedFramebufferTexture(output.id(), GL_COLOR_ATTACHMENT0, out_color.id(), 0);
  glNamedFramebufferTexture(output.id(), GL_COLOR_ATTACHMENT1, out_depth.id(), 0);
  glNamedFramebufferDrawBuffers(output.id(), 2, three);
  check_complete(geometry.id(), "geometry", size);
  check_complete(color.id(), "colour", size);
  check_complete(accumulation.id(), "accumulation", size);
  check_complete(output.id(), "output", size);
  gpu::check_gl("creating render targets");
  w = width;
  h = height;
  ss = samples_per_axis;
}

int FrameTargets::layers_that_fit(int width, int height, int samples_per_axis, double budget_mib, int held) {
  return fit_layers(width, height, samples_per_axis, budget_mib, held, gpu::query_limits()).layers;
}

FrameTargets::LayerFit FrameTargets::fit_layers(int width, int height, int samples_per_axis, double budget_mib, int held,
                                                const gpu::Limits& l) {
  // 8 bytes (RG32UI) + 4 (depth) per supersample and layer. The budget bounds a batch: more
  // scans than fit are composited a batch at a time (the front pass gives every batch its front).
  const int64_t per_layer = std::max<int64_t>(1, bytes_per_layer(width, height, samples_per_axis));
  const auto by_budget = static_cast<int64_t>(budget_mib * 1048576.0);
  // Within three quarters of the memory free (the layers held now count as free): a small GPU
  // gets batches, not an out-of-memory error.
  const int64_t by_free = l.free_bytes ? (std::max<int64_t>(0, *l.free_bytes) + per_layer * held) / 4 * 3 : by_budget;
  // llvmpipe creates no texture over 2 GiB: the RG32UI array stays below it.
  const int64_t by_texture = ((int64_t{1} << 31) - 1) / std::max<int64_t>(1, per_layer / kLayerBytes * kLayerColorBytes);
  const int64_t most = std::max(1, l.max_array_layers);
  LayerFit fit;
  fit.layers = static_cast<int>(std::clamp<int64_t>(std::min(std::min(by_budget, by_free) / per_layer, by_texture), 1, most));
  fit.limited_by = per_layer > by_budget ? "layer_budget"
                   : per_layer > by_free ? "free_memory"
                   : by_texture < 1      ? "texture_size"
                                         : nullptr;
  fit.one_fits = fit.limited_by == nullptr;
  return fit;
}

int FrameTargets::ensure_layers(int wanted, int fit) {
  const int sw = w * ss, sh = h * ss;
  const int n = std::clamp(wanted, 1, fit);
  if (n <= layer_count && layer_count <= fit) return layer_count;
  // layers_that_fit kept n within the memory free; an allocation that fails anyway leaves the
  // framebuffer incomplete (check_complete).
  layer_count = 0;  // not valid until made
  layers = {};
  layers_depth = {};
  layers = gpu::make_texture(GL_TEXTURE_2D_ARRAY);
  glTextureStorage3D(layers.id(), 1, GL_RG32UI, sw, sh, n);
  layers_depth = gpu::make_texture(GL_TEXTURE_2D_ARRAY);
  glTextureStorage3D(layers_depth.id(), 1, GL_DEPTH_COMPONENT32F, sw, sh, n);
  for (GLuint t : {layers.id(), layers_depth.id()}) {
    glTextureParameteri(t, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(t, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  }
  layer_fbo = gpu::make_framebuffer();
  glNamedFramebufferTextureLayer(layer_fbo.id(), GL_COLOR_ATTACHMENT0, layers.id(), 0, 0);
  glNamedFramebufferTextureLayer(layer_fbo.id(), GL_DEPTH_ATTACHMENT, layers_depth.id(), 0, 0);
  check_complete(layer_fbo.id(), "scan layers", fmt::format("{}x{} supersamples x {} layers", sw, sh, n));
  gpu::check_gl("creating the scan layers");
  layer_count = n;
  return n;
}

const gpu::Program& Shaders::get(const std::vector<std::string>& files, const std::vector<std::string>& defines) {
  std::vector<std::string> all = common_;
  all.insert(all.end(), defines.begin(), defines.end());
  const std::string key = fmt::format("{}|{}", fmt::join(files, ","), fmt::join(all, ","));
  auto& slot = cache_[key];
  if (!slot) slot = std::make_unique<gpu::Program>(files, all);
  return *slot;
}

const gpu::Program& scan_program(Shaders& shaders, const std::string& pass_define, const std::vector<std::string>& extra) {
  std::vector<std::string> defines{pass_define};
  defines.insert(defines.end(), extra.begin(), extra.end());
  return shaders.get({"scan.vert.glsl", "scan.frag.glsl"}, defines);
}

void draw_group(const Frame& f, const gpu::Program& program, const GroupDraw& d) {
  if (d.commands == 0) return;
  f.scans.bind(*d.group);
  program.use();
  draw_commands(f, d, d.first_command, d.commands);
}

void draw_group_a_t(const Frame& f, const std::string& pass_define, const std::vector<std::string>& extra,
                    const GroupDraw& d) {
  if (d.commands == 0) return;
  f.scans.bind(*d.group);
  std::vector<std::string> one = extra;
  one.push_back("A_T_ONE 1");
  scan_program(f.shaders, pass_define, one).use();
  draw_commands(f, d, d.first_command, d.ones_commands);
  scan_program(f.shaders, pass_define, extra).use();
  draw_commands(f, d, d.first_command + d.ones_commands, d.commands - d.ones_commands);
}

void draw_commands(const Frame& f, const GroupDraw& d, int first, int count) {
  if (count == 0) return;
  glVertexArrayElementBuffer(f.scans.vao(), d.group->elements.id());
  glBindVertexArray(f.scans.vao());
  glBindBuffer(GL_DRAW_INDIRECT_BUFFER, f.commands);
  // The scans' vertex shader writes four clip distances (COLOR_CLIP) only when some sample lacks
  // a colour; they are enabled for these draws alone (a shader that does not write an enabled
  // one leaves the clipping undefined).
  const bool clip = f.scans.has_uncoloured();
  for (int i = 0; clip && i < 4; ++i) glEnable(GL_CLIP_DISTANCE0 + static_cast<GLenum>(i));
  glMultiDrawElementsIndirect(GL_TRIANGLES, GL_UNSIGNED_INT,
                              reinterpret_cast<const void*>(static_cast<uintptr_t>(first) * sizeof(DrawElementsCommand)),
                              count, 0);
  for (int i = 0; clip && i < 4; ++i) glDisable(GL_CLIP_DISTANCE0 + static_cast<GLenum>(i));
}

}  // namespace texel::render
