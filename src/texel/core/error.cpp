#include "texel/core/error.h"

#include "texel/core/log.h"

namespace texel {

// Control bytes escaped here, not only when printed: what() is a C string, and a NUL quoted from a
// binary file would cut the message short.
Error::Error(const std::string& what) : std::runtime_error(escape_control(with_paths_shown(what))) {}

void fail(const std::filesystem::path& file, const std::string& message) {
  if (file.empty()) throw Error(message);
  throw Error(fmt::format("{}: {}", file.string(), message));
}

void internal_error(const char* file, int line, const std::string& message) {
  throw InternalError(fmt::format("internal error at {}:{}: {}", file, line, message));
}

}  // namespace texel
