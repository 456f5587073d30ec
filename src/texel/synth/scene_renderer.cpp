#include "texel/synth/scene_renderer.h"

#include <algorithm>
#include <vector>

#include "texel/core/error.h"
#include "texel/gpu/context.h"
#include "texel/gpu/gl_objects.h"
#include "texel/gpu/shader.h"

namespace texel::synth {

Mat4d clip_from_camera(const Intrinsics& k, double near) {
  // Pixel position of a camera point (X, Y, Z), z = -Z > 0: pu = fx X/z + cx, pv = -fy Y/z + cy
  // (pixel centres at u + 0.5). NDC x = 2 pu/w - 1, NDC y = 2 pv/h - 1 (rows top first),
  // NDC depth = near / z (reversed: 1 at the near plane, 0 at infinity), w_clip = z.
  Mat4d m = Mat4d::Zero();
  m(0, 0) = 2 * k.fx / k.w;
  m(0, 2) = 1 - 2 * k.cx / k.w;
  m(1, 1) = -2 * k.fy / k.h;
  m(1, 2) = 1 - 2 * k.cy / k.h;
  m(2, 3) = near;
  m(3, 2) = -1;
  return m;
}

namespace {

struct GpuMesh {
  gpu::VertexArray vao;
  gpu::Buffer positions, uvs, colors, indices;
  GLsizei count = 0;
  int material = 0;
};

// An offscreen float target with a depth buffer, resized on demand.
struct Target {
  gpu::Framebuffer fbo;
  gpu::Texture color;
  gpu::Renderbuffer depth;
  int w = 0, h = 0;
  GLenum format = 0;

  void ensure(int width, int height, GLenum internal_format) {
    if (fbo && w == width && h == height && format == internal_format) return;
    fbo = gpu::make_framebuffer();
    color = gpu::make_texture(GL_TEXTURE_2D);
    glTextureStorage2D(color.id(), 1, internal_format, width, height);
    depth = gpu::make_renderbuffer();
    glNamedRenderbufferStorage(depth.id(), GL_DEPTH_COMPONENT32F, width, height);
    glNamedFramebufferTexture(fbo.id(), GL_COLOR_ATTACHMENT0, color.id(), 0);
    glNamedFramebufferRenderbuffer(fbo.id(), GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth.id());
    if (glCheckNamedFramebufferStatus(fbo.id(), GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw Error(fmt::format("synth: cannot create a {}x{} float render target", width, height));
    w = width;
    h = height;
    format = internal_format;
    gpu::check_gl("creating a synth render target");
  }
};

}  // namespace

struct SceneRenderer::Impl {
  const Scene& scene;
  gpu::Program color_program, range_program;
  std::vector<GpuMesh> meshes;
  std::vector<gpu::Texture> textures;
  double near = 1e-4;
  GLint max_size = 0;
  mutable Target target;

  explicit Impl(const Scene& s)
      : scene(s),
        color_program({"synth_scene.vert.glsl", "synth_scene.frag.glsl"}),
        range_program({"synth_scene.vert.glsl", "synth_scene.frag.glsl"}, {"SYNTH_RANGE"}) {
    // Reversed float depth keeps relative precision at every distance, so the near plane can sit
    // far inside the scene's scale.
    near = std::max(1e-6, 1e-4 * s.bounds().size().norm());
    GLint rb = 0, tex = 0;
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &rb);
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &tex);
    max_size = std::min(rb, tex);
    for (const Texture& t : s.textures) textures.push_back(upload(t));
    for (const Mesh& m : s.meshes) meshes.push_back(upload(m));
    gpu::check_gl("uploading the synth scene");
  }

  static gpu::Texture upload(const Texture& t) {
    TEXEL_CHECK(t.rgba.c == 4 && !t.rgba.empty(), "scene textures must be RGBA8");
    gpu::Texture tex = gpu::make_texture(GL_TEXTURE_2D);
    const int levels = 1 + static_cast<int>(std::floor(std::log2(std::max(t.rgba.w, t.rgba.h))));
    glTextureStorage2D(tex.id(), levels, GL_SRGB8_ALPHA8, t.rgba.w, t.rgba.h);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage2D(tex.id(), 0, 0, 0, t.rgba.w, t.rgba.h, GL_RGBA, GL_UNSIGNED_BYTE, t.rgba.data.data());
    // Mipmaps filter texture detail finer than a (super)sample, as a camera's pixel area would.
    glGenerateTextureMipmap(tex.id());
    glTextureParameteri(tex.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTextureParameteri(tex.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    const GLint wrap = t.repeat ? GL_REPEAT : GL_CLAMP_TO_EDGE;
    glTextureParameteri(tex.id(), GL_TEXTURE_WRAP_S, wrap);
    glTextureParameteri(tex.id(), GL_TEXTURE_WRAP_T, wrap);
    return tex;
  }

  static GpuMesh upload(const Mesh& m) {
    GpuMesh g;
    g.material = m.material;
    g.count = static_cast<GLsizei>(m.indices.size());
    g.vao = gpu::make_vertex_array();
    // One float attribute per vertex at `location` (its own buffer and binding), `n` components;
    // an empty array leaves it off (the shader then reads the generic value set in draw()).
    const size_t vertices = m.positions.size() / 3;
    auto attribute = [&](gpu::Buffer& buffer, GLuint location, int n, const std::vector<float>& data) {
      if (data.empty()) return;
      TEXEL_CHECK(data.size() == vertices * static_cast<size_t>(n), "attribute count differs from vertex count");
      buffer = gpu::make_buffer();
      glNamedBufferStorage(buffer.id(), static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(), 0);
      glVertexArrayVertexBuffer(g.vao.id(), location, buffer.id(), 0, n * static_cast<GLsizei>(sizeof(float)));
      glVertexArrayAttribFormat(g.vao.id(), location, n, GL_FLOAT, GL_FALSE, 0);
      glVertexArrayAttribBinding(g.vao.id(), location, location);
      glEnableVertexArrayAttrib(g.vao.id(), location);
    };
    attribute(g.positions, 0, 3, m.positions);
    attribute(g.uvs, 1, 2, m.uvs);
    attribute(g.colors, 2, 4, m.colors);
    g.indices = gpu::make_buffer();
    glNamedBufferStorage(g.indices.id(), static_cast<GLsizeiptr>(m.indices.size() * sizeof(uint32_t)), m.indices.data(), 0);
    glVertexArrayElementBuffer(g.vao.id(), g.indices.id());
    return g;
  }

  // Draws the scene into the target (w x h, `channels` float channels) and reads it back.
  ImageF draw(const gpu::Program& program, const Intrinsics& k, const Mat4d& world_from_sensor, int channels) const {
    if (k.w > max_size || k.h > max_size)
      throw Error(fmt::format("a {}x{} render exceeds the GL limit of {} pixels per side", k.w, k.h, max_size));
    target.ensure(k.w, k.h, channels == 4 ? GL_RGBA32F : GL_RG32F);
    const Mat4d sensor_from_world = world_from_sensor.inverse();
    const Mat4f clip_from_world = (clip_from_camera(k, near) * sensor_from_world).cast<float>();
    program.set("u_clip_from_world", clip_from_world);
    program.set("u_sensor_from_world", Mat4f(sensor_from_world.cast<float>()));
    program.set("u_texture", 0);

    // State this pass needs; the GL defaults are restored at the end, so a context shared with
    // the model renderer is left as it was found.
    glBindFramebuffer(GL_FRAMEBUFFER, target.fbo.id());
    glViewport(0, 0, k.w, k.h);
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    glDepthMask(GL_TRUE);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    const float zero[4] = {0, 0, 0, 0};
    const float far_depth = 0;
    glClearNamedFramebufferfv(target.fbo.id(), GL_COLOR, 0, zero);
    glClearNamedFramebufferfv(target.fbo.id(), GL_DEPTH, 0, &far_depth);
    program.use();
    for (const GpuMesh& m : meshes) {
      if (!m.colors) glVertexAttrib4f(2, 1, 1, 1, 1);  // the colour of a mesh without vertex colours
      const Material& mat = scene.materials.at(static_cast<size_t>(m.material));
      const bool textured = mat.texture >= 0 && m.uvs;
      program.set("u_base_color", mat.base_color);
      program.set("u_has_texture", textured ? 1 : 0);
      program.set("u_alpha_cutoff", mat.alpha_cutoff);
      glBindTextureUnit(0, textured ? textures.at(static_cast<size_t>(mat.texture)).id() : 0);
      glBindVertexArray(m.vao.id());
      glDrawElements(GL_TRIANGLES, m.count, GL_UNSIGNED_INT, nullptr);
    }
    ImageF img(k.w, k.h, channels);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, k.w, k.h, channels == 4 ? GL_RGBA : GL_RG, GL_FLOAT, img.data.data());
    glBindVertexArray(0);
    glBindTextureUnit(0, 0);
    glUseProgram(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
    glDepthFunc(GL_LESS);
    glDisable(GL_DEPTH_TEST);
    gpu::check_gl("rendering the synth scene");
    return img;
  }
};

SceneRenderer::SceneRenderer(const Scene& scene) : impl_(std::make_unique<Impl>(scene)) {}
SceneRenderer::~SceneRenderer() = default;

int SceneRenderer::max_size() const { return impl_->max_size; }

ImageF SceneRenderer::color(const Intrinsics& k, const Mat4d& world_from_camera, int supersample) const {
  TEXEL_CHECK(supersample >= 1, "supersample must be >= 1");
  const int s = supersample;
  const ImageF hi = impl_->draw(impl_->color_program, k.scaled_to(k.w * s, k.h * s), world_from_camera, 4);
  if (s == 1) return hi;
  // Box filter over the s x s samples of each pixel: their centres average to the pixel centre.
  ImageF out(k.w, k.h, 4);
  const float inv = 1.0f / static_cast<float>(s * s);
  for (int y = 0; y < k.h; ++y)
    for (int x = 0; x < k.w; ++x)
      for (int c = 0; c < 4; ++c) {
        float sum = 0;
        for (int j = 0; j < s; ++j)
          for (int i = 0; i < s; ++i) sum += hi.at(x * s + i, y * s + j, c);
        out.at(x, y, c) = sum * inv;
      }
  return out;
}

ImageF SceneRenderer::range(const Intrinsics& k, const Mat4d& world_from_sensor) const {
  return impl_->draw(impl_->range_program, k, world_from_sensor, 2);
}

}  // namespace texel::synth
