#include "texel/render/frame.h"

#include <fmt/format.h>

#include "texel/core/error.h"
#include "texel/gpu/context.h"

namespace texel::render {

namespace {

gpu::Texture target(GLenum format, int w, int h) {
  gpu::Texture t = gpu::make_texture(GL_TEXTURE_2D);
  glTextureStorage2D(t.id(), 1, format, w, h);
  glTextureParameteri(t.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTextureParameteri(t.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  return t;
}

void check_complete(GLuint fbo, const char* what) {
  const GLenum s = glCheckNamedFramebufferStatus(fbo, GL_FRAMEBUFFER);
  if (s != GL_FRAMEBUFFER_COMPLETE) throw InternalError(fmt::format("{} framebuffer incomplete (0x{:x})", what, s));
}

}  // namespace

void FrameTargets::ensure(int width, int height, int samples_per_axis) {
  if (width == w && height == h && samples_per_axis == ss) return;
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  const int sw = width * samples_per_axis, sh = height * samples_per_axis;
  if (width <= 0 || height <= 0 || sw > max_size || sh > max_size)
    throw Error(fmt::format("render size {}x{} with {}x{} samples exceeds the GPU limit {}", width, height,
                            samples_per_axis, samples_per_axis, max_size));
  w = width;
  h = height;
  ss = samples_per_axis;
  g0 = target(GL_RGBA32F, sw, sh);
  g1 = target(GL_RGBA16F, sw, sh);
  g2 = target(GL_RGBA16F, sw, sh);
  depth = target(GL_DEPTH_COMPONENT32F, sw, sh);
  accum = target(GL_RGBA32F, sw, sh);
  accum_depth = target(GL_DEPTH_COMPONENT32F, sw, sh);
  out_color = target(GL_RGBA8, w, h);
  out_depth = target(GL_R32F, w, h);
  pixel_accum = target(GL_RGBA32F, w, h);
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
  glNamedFramebufferTexture(accumulation.id(), GL_DEPTH_ATTACHMENT, accum_depth.id(), 0);
  pixel = gpu::make_framebuffer();
  glNamedFramebufferTexture(pixel.id(), GL_COLOR_ATTACHMENT0, pixel_accum.id(), 0);
  output = gpu::make_framebuffer();
  glNamedFramebufferTexture(output.id(), GL_COLOR_ATTACHMENT0, out_color.id(), 0);
  glNamedFramebufferTexture(output.id(), GL_COLOR_ATTACHMENT1, out_depth.id(), 0);
  glNamedFramebufferDrawBuffers(output.id(), 2, three);
  check_complete(geometry.id(), "geometry");
  check_complete(color.id(), "colour");
  check_complete(accumulation.id(), "accumulation");
  check_complete(output.id(), "output");
  check_complete(pixel.id(), "pixel");
  gpu::check_gl("creating render targets");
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
  if (d.count == 0) return;
  f.scans.bind(*d.group);
  program.use();
  glVertexArrayElementBuffer(f.scans.vao(), d.group->elements.id());
  glBindVertexArray(f.scans.vao());
  glBindBuffer(GL_DRAW_INDIRECT_BUFFER, f.commands);
  glMultiDrawElementsIndirect(GL_TRIANGLES, GL_UNSIGNED_INT,
                              reinterpret_cast<const void*>(static_cast<uintptr_t>(d.first_command) * sizeof(DrawElementsCommand)),
                              d.count, 0);
}

}  // namespace texel::render
