#include "stdout_check.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>

#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include "texel/core/error.h"

namespace texel::app {

std::optional<std::string> stdout_write_error() {
  errno = 0;
  std::cout.flush();
  const bool flushed = std::fflush(stdout) == 0;
  const int why = errno;
  if (std::cout && flushed && !std::ferror(stdout)) return std::nullopt;
  // The failed write may have come earlier (errno long gone): a pipe or socket there is a reader
  // that left.
  struct stat st {};
  const bool pipe = fstat(STDOUT_FILENO, &st) == 0 && (S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode));
  if (why == EPIPE || (why == 0 && pipe)) return std::nullopt;
  return fmt::format("stdout: write failed{}", why ? std::string(": ") + std::strerror(why) : std::string(" (disk full or device error)"));
}

void print_to_stdout_checked(const std::string& text) {
  std::fwrite(text.data(), 1, text.size(), stdout);
  if (auto e = stdout_write_error()) throw Error(*e);
}

}  // namespace texel::app
