#pragma once
// "1 scan", "3 scans": counts in messages read as English.
#include <cstddef>
#include <string>
#include <string_view>

#include <fmt/format.h>

namespace texel {

// `n` and the noun, plural unless n is 1 (`plural` when the noun does not just take an s).
inline std::string counted(size_t n, std::string_view noun, std::string_view plural = {}) {
  if (n == 1) return fmt::format("1 {}", noun);
  return plural.empty() ? fmt::format("{} {}s", n, noun) : fmt::format("{} {}", n, plural);
}

}  // namespace texel
