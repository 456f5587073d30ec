#pragma once
// Shader programs from the .glsl files embedded at build time. Stage by file name
// (*.vert.glsl, *.frag.glsl, *.comp.glsl, *.geom.glsl); variants by prepended #defines;
// `#include "file.glsl"` inlines another embedded file. #line directives keep driver
// messages pointing at the right file, and errors print the file, line and numbered source.
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "texel/gpu/gl_objects.h"

namespace texel::gpu {

const std::map<std::string, const char*>& embedded_shaders();
// The text of an embedded shader; throws InternalError when there is none of that name.
std::string shader_source(const std::string& name);

class Program {
 public:
  Program() = default;
  // Compiles and links; throws texel::Error with the file name, line and source on failure.
  Program(const std::vector<std::string>& files, const std::vector<std::string>& defines = {});
  GLuint id() const { return handle_.id(); }
  void use() const { glUseProgram(handle_.id()); }
  GLint location(const char* name) const;

  void set(const char* name, int v) const { glProgramUniform1i(id(), location(name), v); }
  void set(const char* name, unsigned v) const { glProgramUniform1ui(id(), location(name), v); }
  void set(const char* name, float v) const { glProgramUniform1f(id(), location(name), v); }
  void set(const char* name, const Eigen::Vector2f& v) const { glProgramUniform2fv(id(), location(name), 1, v.data()); }
  void set(const char* name, const Eigen::Vector3f& v) const { glProgramUniform3fv(id(), location(name), 1, v.data()); }
  void set(const char* name, const Eigen::Vector4f& v) const { glProgramUniform4fv(id(), location(name), 1, v.data()); }
  void set(const char* name, const Eigen::Matrix3f& m) const { glProgramUniformMatrix3fv(id(), location(name), 1, GL_FALSE, m.data()); }
  void set(const char* name, const Eigen::Matrix4f& m) const { glProgramUniformMatrix4fv(id(), location(name), 1, GL_FALSE, m.data()); }

 private:
  ProgramHandle handle_;
  mutable std::map<std::string, GLint> locations_;
};

}  // namespace texel::gpu
