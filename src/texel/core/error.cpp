#include "texel/core/error.h"

#include "texel/core/log.h"

namespace texel {

namespace {
// what() is a C string: a NUL quoted from a binary file would cut the message short. The other
// control bytes are escaped when the message is printed (main.cpp, which also cuts it at a line
// break, and the log's formatter).
std::string nul_escaped(std::string text) {
  for (size_t at = text.find('\0'); at != std::string::npos; at = text.find('\0', at)) text.replace(at, 1, "\\x00");
  return text;
}
}  // namespace

Error::Error(const std::string& what) : std::runtime_error(nul_escaped(with_paths_shown(what))) {}

void fail(const std::filesystem::path& file, const std::string& message) {
  if (file.empty()) throw Error(message);
  // A line break in the file's name would end the printed message at it (main.cpp keeps the
  // first line), so the name's control bytes are shown as \xNN here.
  // (The staging folder shown as the output first: its raw name is what with_paths_shown knows.)
  throw Error(fmt::format("{}: {}", escape_control(with_paths_shown(file.string())), message));
}

void internal_error(const char* file, int line, const std::string& message) {
  throw InternalError(fmt::format("internal error at {}:{}: {}", file, line, message));
}

}  // namespace texel
