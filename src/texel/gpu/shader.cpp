#include "texel/gpu/shader.h"

#include <cstring>
#include <regex>
#include <sstream>

#include <fmt/format.h>

#include "texel/core/error.h"

namespace texel::gpu {

std::string shader_source(const std::string& name) {
  const auto& table = embedded_shaders();
  auto it = table.find(name);
  if (it == table.end()) throw InternalError("no embedded shader named " + name);
  return it->second;
}

namespace {

GLenum stage_of(const std::string& file) {
  if (file.find(".vert.") != std::string::npos) return GL_VERTEX_SHADER;
  if (file.find(".frag.") != std::string::npos) return GL_FRAGMENT_SHADER;
  if (file.find(".comp.") != std::string::npos) return GL_COMPUTE_SHADER;
  if (file.find(".geom.") != std::string::npos) return GL_GEOMETRY_SHADER;
  throw InternalError("cannot tell the shader stage of " + file);
}

// Expands #include lines; `files` collects the source-string numbers used in #line.
std::string expand(const std::string& name, std::vector<std::string>& files, int depth) {
  if (depth > 8) throw InternalError("shader #include nesting too deep at " + name);
  const int id = static_cast<int>(files.size());
  files.push_back(name);
  std::istringstream in(shader_source(name));
  std::string out = fmt::format("#line 1 {}\n", id), line;
  static const std::regex include_re(R"(^\s*#include\s+"([^"]+)\")");
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    std::smatch m;
    if (std::regex_search(line, m, include_re)) {
      out += expand(m[1].str(), files, depth + 1);
      out += fmt::format("#line {} {}\n", n + 1, id);
    } else {
      out += line + "\n";
    }
  }
  return out;
}

std::string numbered(const std::string& src) {
  std::istringstream in(src);
  std::string line, out;
  for (int n = 1; std::getline(in, line); ++n) out += fmt::format("{:4} | {}\n", n, line);
  return out;
}

// Rewrites "S:L(C)" / "S(L)" source-string prefixes into file names.
std::string name_sources(const std::string& log, const std::vector<std::string>& files) {
  std::string out = log;
  for (size_t i = files.size(); i-- > 0;) {
    out = std::regex_replace(out, std::regex("(^|\\n)" + std::to_string(i) + ":(\\d+)"), "$1" + files[i] + ":$2");
    out = std::regex_replace(out, std::regex("(^|\\n)" + std::to_string(i) + "\\((\\d+)\\)"), "$1" + files[i] + ":$2");
  }
  return out;
}

}  // namespace

Program::Program(const std::vector<std::string>& files, const std::vector<std::string>& defines) {
  std::string prelude = "#version 450 core\n";
  for (const auto& d : defines) prelude += "#define " + d + "\n";
  GLuint prog = glCreateProgram();
  handle_ = ProgramHandle(prog);
  std::vector<GLuint> shaders;
  for (const auto& file : files) {
    std::vector<std::string> names;
    const std::string body = expand(file, names, 0);
    const std::string src = prelude + body;
    GLuint sh = glCreateShader(stage_of(file));
    const char* p = src.c_str();
    glShaderSource(sh, 1, &p, nullptr);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      GLint len = 0;
      glGetShaderiv(sh, GL_INFO_LOG_LENGTH, &len);
      std::string log(static_cast<size_t>(std::max(len, 1)), '\0');
      glGetShaderInfoLog(sh, len, nullptr, log.data());
      log.resize(std::strlen(log.c_str()));
      glDeleteShader(sh);
      throw Error(fmt::format("shader {} failed to compile:\n{}\n--- source ({}, defines: {}) ---\n{}", file,
                              name_sources(log, names), file, fmt::join(defines, " "), numbered(shader_source(file))));
    }
    glAttachShader(prog, sh);
    shaders.push_back(sh);
  }
  glLinkProgram(prog);
  for (GLuint sh : shaders) {
    glDetachShader(prog, sh);
    glDeleteShader(sh);
  }
  GLint ok = 0;
  glGetProgramiv(prog, GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetProgramiv(prog, GL_INFO_LOG_LENGTH, &len);
    std::string log(static_cast<size_t>(std::max(len, 1)), '\0');
    glGetProgramInfoLog(prog, len, nullptr, log.data());
    log.resize(std::strlen(log.c_str()));
    throw Error(fmt::format("shader program ({}) failed to link:\n{}", fmt::join(files, ", "), log));
  }
}

GLint Program::location(const char* name) const {
  auto it = locations_.find(name);
  if (it != locations_.end()) return it->second;
  const GLint loc = glGetUniformLocation(id(), name);
  locations_[name] = loc;
  return loc;
}

}  // namespace texel::gpu
