#include "texel/core/error.h"

#include "texel/core/log.h"

namespace texel {

Error::Error(const std::string& what) : std::runtime_error(with_paths_shown(what)) {}

void fail(const std::filesystem::path& file, const std::string& message) {
  if (file.empty()) throw Error(message);
  throw Error(fmt::format("{}: {}", file.string(), message));
}

void internal_error(const char* file, int line, const std::string& message) {
  throw InternalError(fmt::format("internal error at {}:{}: {}", file, line, message));
}

}  // namespace texel
