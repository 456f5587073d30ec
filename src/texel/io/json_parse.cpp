#include "texel/io/json_parse.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>
#include <unordered_set>
#include <vector>

#include "texel/core/error.h"

namespace fs = std::filesystem;

namespace texel {

namespace {

// Where the scanner is: one entry per open array/object.
struct Level {
  bool object = false;
  bool expect_key = false;  // objects: the next string is a key
  std::string key;          // objects: the current member's key
  size_t index = 0;         // arrays: the current element's index
  std::unordered_set<std::string> keys;  // objects: the keys so far (a repeated one is refused)
};

// "frames[0].transform_matrix[1][2]"; long paths keep their first and last components.
std::string path_of(const std::vector<Level>& stack) {
  std::vector<std::string> parts;
  for (const Level& l : stack) parts.push_back(l.object ? (l.key.empty() ? std::string() : "." + l.key) : fmt::format("[{}]", l.index));
  std::string out;
  const size_t n = parts.size();
  for (size_t i = 0; i < n; ++i) {
    if (n > 10 && i == 4) {
      out += fmt::format("...({} levels)", n - 8);
      i = n - 4;
    }
    out += parts[i];
  }
  if (!out.empty() && out[0] == '.') out.erase(0, 1);
  return out;
}

// "frame 3: 'depth_unit_scale_factor'" for frames[3].depth_unit_scale_factor, else "'path'".
std::string describe(const std::vector<Level>& stack) {
  const std::string p = path_of(stack);
  if (stack.size() >= 3 && stack[0].object && stack[0].key == "frames" && !stack[1].object && stack[2].object) {
    const std::string prefix = fmt::format("frames[{}].", stack[1].index);
    if (p.rfind(prefix, 0) == 0) return fmt::format("frame {}: '{}'", stack[1].index, p.substr(prefix.size()));
  }
  return "'" + (p.empty() ? std::string("(top level)") : p) + "'";
}

int line_at(std::string_view text, size_t pos) {
  int line = 1;
  for (size_t i = 0; i < pos && i < text.size(); ++i) line += text[i] == '\n';
  return line;
}

// A light scan of the text ahead of nlohmann (which reports syntax errors): nesting depth, the
// number of values (nlohmann's tree takes 30-40 times a small value's text: a 100 MB array ran a
// process out of memory), a key given twice in one object (nlohmann keeps the last, so which
// value counts would be silent) and numbers that overflow a double. Tolerant of anything it does
// not understand.
void prescan(std::string_view text, const fs::path& file) {
  std::vector<Level> stack;
  std::string last_string;
  size_t values = 1;  // the top level; then one per container and per comma (an upper bound)
  auto count_value = [&](size_t at) {
    if (++values > kMaxJsonValues)
      failf(file, "too large: more than {} JSON values (at line {}, in {})", kMaxJsonValues, line_at(text, at),
            describe(stack));
  };
  const size_t n = text.size();
  for (size_t i = 0; i < n; ++i) {
    const char c = text[i];
    if (c == '"') {
      const size_t start = i + 1;
      for (++i; i < n && text[i] != '"'; ++i)
        if (text[i] == '\\') ++i;
      last_string.assign(text.substr(start, std::min(i, n) - start));
      if (!stack.empty() && stack.back().object && stack.back().expect_key) {
        Level& l = stack.back();
        l.key = last_string;
        l.expect_key = false;
        if (!l.keys.insert(last_string).second)
          failf(file, "malformed JSON: {} is given twice in one object (line {}); which value counts would be "
                      "a guess", describe(stack), line_at(text, start));
      }
    } else if (c == '{' || c == '[') {
      count_value(i);
      if (static_cast<int>(stack.size()) >= kMaxJsonDepth)
        failf(file, "malformed JSON: nested deeper than {} levels at line {} (in {})", kMaxJsonDepth, line_at(text, i),
              describe(stack));
      Level l;
      l.object = c == '{';
      l.expect_key = l.object;
      stack.push_back(std::move(l));
    } else if (c == '}' || c == ']') {
      if (!stack.empty()) stack.pop_back();
    } else if (c == ',') {
      count_value(i);
      if (!stack.empty()) {
        if (stack.back().object) stack.back().expect_key = true;
        else ++stack.back().index;
      }
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      size_t j = i + 1;
      while (j < n && (std::isdigit(static_cast<unsigned char>(text[j])) || text[j] == '.' || text[j] == 'e' ||
                       text[j] == 'E' || text[j] == '+' || text[j] == '-'))
        ++j;
      const std::string tok(text.substr(i, j - i));
      errno = 0;
      const double v = std::strtod(tok.c_str(), nullptr);
      if (std::isinf(v))
        failf(file, "{} is not finite: {} is too large for a double (line {})", describe(stack),
              tok.size() > 40 ? tok.substr(0, 40) + "..." : tok, line_at(text, i));
      i = j - 1;
    }
  }
}

}  // namespace

nlohmann::json parse_json_text(std::string_view text, const fs::path& file) {
  if (text.empty()) fail(file, "empty file (0 bytes), expected a JSON object");
  prescan(text, file);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.what() reads "[json.exception.parse_error.101] parse error at line 3, column 5: ..."
    std::string what = e.what();
    const auto pos = what.find("] ");
    what = pos == std::string::npos ? what : what.substr(pos + 2);
    // The parser stopping at the very end means the text is cut short rather than mistyped.
    if (e.byte >= text.size() && text.find_first_not_of(" \t\r\n") != std::string_view::npos)
      fail(file, "truncated JSON (ends inside an unfinished value): " + what);
    fail(file, "malformed JSON: " + what);
  } catch (const nlohmann::json::exception& e) {
    std::string what = e.what();
    const auto pos = what.find("] ");
    fail(file, "malformed JSON: " + (pos == std::string::npos ? what : what.substr(pos + 2)));
  }
}

}  // namespace texel
