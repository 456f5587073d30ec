#pragma once
// ASCII lower case for names texel compares without regard to case (file extensions, file names).
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>

namespace texel {

inline std::string lower_case(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// A path's extension in lower case, with its dot (".png"); "" when it has none.
inline std::string lower_extension(const std::filesystem::path& p) { return lower_case(p.extension().string()); }

}  // namespace texel
