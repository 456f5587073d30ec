#pragma once
// Two kinds of failure (STYLE.md): bad user input throws texel::Error with a one-line message
// that names the file; broken invariants throw texel::InternalError with their location.
#include <filesystem>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace texel {

class Error : public std::runtime_error {
 public:
  // A staging folder in the message (AtomicDir, while it is alive) is shown as the output the
  // user named: the error is printed after the staging folder is gone (log.h ShowPathAs).
  explicit Error(const std::string& what);
  explicit Error(const char* what) : Error(std::string(what)) {}
};

// What does not fit: a buffer or target over the GPU's memory or limits (gpu::check_fits, an
// allocation's GL_OUT_OF_MEMORY, the fragment lists' buffer-texture limit) or over a budget the
// user set (--list-budget). Still a user-facing Error; bench's auto catches this kind alone from
// its lists candidate (not run), so a shader or GL failure there still fails the bench.
class DoesNotFit : public Error {
 public:
  using Error::Error;
};

class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

// "FILE: message" as one line.
[[noreturn]] void fail(const std::filesystem::path& file, const std::string& message);

template <typename... Args>
[[noreturn]] void failf(const std::filesystem::path& file, fmt::format_string<Args...> f, Args&&... args) {
  fail(file, fmt::format(f, std::forward<Args>(args)...));
}

[[noreturn]] void internal_error(const char* file, int line, const std::string& message);
#define TEXEL_CHECK(cond, msg)                                     \
  do {                                                             \
    if (!(cond)) ::texel::internal_error(__FILE__, __LINE__, msg); \
  } while (0)

}  // namespace texel
