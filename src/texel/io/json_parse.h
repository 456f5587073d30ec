#pragma once
// Parsing of user JSON files (transforms.json, Open3D intrinsics, ...) with one-line errors that
// name the file: nesting is limited before nlohmann parses (deep nesting must not exhaust the
// stack), and a number that overflows a double (1e999) is reported with the key that holds it.
#include <filesystem>
#include <string_view>

#include <nlohmann/json.hpp>

namespace texel {

// Deepest nesting of arrays/objects accepted (nerfstudio files need about 5).
constexpr int kMaxJsonDepth = 100;

// Most values (scalars, arrays, objects) in one file: 50,000 frames of 40 values each. Beyond it
// the parsed tree alone would take gigabytes.
constexpr size_t kMaxJsonValues = size_t(1) << 21;

// Parses `text` (the contents of `file`); throws texel::Error "FILE: ..." on malformed or
// truncated JSON, nesting deeper than kMaxJsonDepth, more than kMaxJsonValues values, a key
// repeated within an object, or a number too large for a double.
nlohmann::json parse_json_text(std::string_view text, const std::filesystem::path& file);

}  // namespace texel
