#pragma once
// RAII owners of OpenGL objects (move-only). A context must be current when they are
// created and destroyed.
#include <utility>

#include <epoxy/gl.h>

namespace texel::gpu {

template <void (*Delete)(GLuint)>
class GlHandle {
 public:
  GlHandle() = default;
  explicit GlHandle(GLuint id) : id_(id) {}
  ~GlHandle() { reset(); }
  GlHandle(GlHandle&& o) noexcept : id_(std::exchange(o.id_, 0)) {}
  GlHandle& operator=(GlHandle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, 0);
    }
    return *this;
  }
  GlHandle(const GlHandle&) = delete;
  GlHandle& operator=(const GlHandle&) = delete;
  GLuint id() const { return id_; }
  explicit operator bool() const { return id_ != 0; }
  void reset() {
    if (id_) Delete(id_);
    id_ = 0;
  }

 private:
  GLuint id_ = 0;
};

namespace detail {
inline void del_buffer(GLuint id) { glDeleteBuffers(1, &id); }
inline void del_texture(GLuint id) { glDeleteTextures(1, &id); }
inline void del_framebuffer(GLuint id) { glDeleteFramebuffers(1, &id); }
inline void del_renderbuffer(GLuint id) { glDeleteRenderbuffers(1, &id); }
inline void del_vertex_array(GLuint id) { glDeleteVertexArrays(1, &id); }
inline void del_program(GLuint id) { glDeleteProgram(id); }
inline void del_query(GLuint id) { glDeleteQueries(1, &id); }
}  // namespace detail

using Buffer = GlHandle<detail::del_buffer>;
using Texture = GlHandle<detail::del_texture>;
using Framebuffer = GlHandle<detail::del_framebuffer>;
using Renderbuffer = GlHandle<detail::del_renderbuffer>;
using VertexArray = GlHandle<detail::del_vertex_array>;
using ProgramHandle = GlHandle<detail::del_program>;
using Query = GlHandle<detail::del_query>;

inline Buffer make_buffer() {
  GLuint id = 0;
  glCreateBuffers(1, &id);
  return Buffer(id);
}
inline Query make_query(GLenum target) {
  GLuint id = 0;
  glCreateQueries(target, 1, &id);
  return Query(id);
}
inline Texture make_texture(GLenum target) {
  GLuint id = 0;
  glCreateTextures(target, 1, &id);
  return Texture(id);
}
inline Framebuffer make_framebuffer() {
  GLuint id = 0;
  glCreateFramebuffers(1, &id);
  return Framebuffer(id);
}
inline Renderbuffer make_renderbuffer() {
  GLuint id = 0;
  glCreateRenderbuffers(1, &id);
  return Renderbuffer(id);
}
inline VertexArray make_vertex_array() {
  GLuint id = 0;
  glCreateVertexArrays(1, &id);
  return VertexArray(id);
}

}  // namespace texel::gpu
