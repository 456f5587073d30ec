#include "cli_errors.h"

#include <cerrno>
#include <cstdlib>
#include <regex>
#include <sstream>

namespace texel::app {

namespace {

// The option of the parsed subcommand (or of the top level) called `name` ("--width"), if any.
const CLI::Option* find_option(const CLI::App& app, const std::string& name) {
  std::vector<const CLI::App*> apps = {&app};
  for (const CLI::App* sub : app.get_subcommands()) apps.insert(apps.begin(), sub);
  for (const CLI::App* a : apps)
    for (const CLI::Option* o : a->get_options())
      if (o->check_name(name)) return o;
  return nullptr;
}

bool is_integer_type(const std::string& type) { return type.rfind("INT", 0) == 0 || type.rfind("UINT", 0) == 0; }

// An integer with a leading 0 after any blanks (strtoll skips them): "010", " 0x10", "-08".
const std::regex& leading_zero() {
  static const std::regex r("\\s*[+-]?0[0-9A-Za-z].*");
  return r;
}

std::string what_it_expects(const CLI::Option* o) {
  if (!o) return "a value";
  const std::string type = o->get_type_name();
  if (type.rfind("UINT", 0) == 0) return "a whole number >= 0";
  if (type.rfind("INT", 0) == 0) return "a whole number";
  if (type.rfind("FLOAT", 0) == 0) return "a number";
  return "a value";
}

std::string conversion(const std::string& name, const std::string& value, const CLI::App& app) {
  const CLI::Option* o = find_option(app, name);
  if (o && is_integer_type(o->get_type_name())) {
    // A leading 0 (CLI11 reads 010 as octal, and fails on 08): see empty_value_error.
    if (std::regex_match(value, leading_zero()))
      return name + ": expected " + what_it_expects(o) + " in decimal digits without a leading 0, got '" + value + "'";
    // An integer written plainly but beyond the type's range, or a number that is not one.
    if (std::regex_match(value, std::regex("[+-]?[0-9]+")))
      return name + ": " + value + " is out of range for " + what_it_expects(o);
    errno = 0;
    char* end = nullptr;
    const double d = std::strtod(value.c_str(), &end);
    if (!value.empty() && *end == '\0' && errno == 0 && d == static_cast<double>(static_cast<long long>(d)))
      return name + ": expected " + what_it_expects(o) + " written as digits, got '" + value + "'";
  }
  return name + ": expected " + what_it_expects(o) + ", got '" + value + "'";
}

// A top-level option: "--name" or "--name=..." of `app`, or "-abc" made of its short flags (they
// take no value).
bool is_top_level_option(const CLI::App& app, const std::string& a) {
  auto known = [&](const std::string& name) {
    for (const CLI::Option* o : app.get_options())
      if (o->check_name(name)) return true;
    return false;
  };
  if (a.rfind("--", 0) == 0) return known(a.substr(0, a.find('=')));
  for (size_t i = 1; i < a.size(); ++i)
    if (!known(std::string("-") + a[i])) return false;
  return true;
}

}  // namespace

std::string top_level_error(const CLI::App& app, const std::vector<std::string>& args, const std::string& command_names) {
  for (const std::string& a : args) {
    if (a == "--") break;  // what follows is CLI11's to place
    if (a.size() > 1 && a[0] == '-') {
      if (is_top_level_option(app, a)) continue;
      return "unknown option '" + a + "' (texel --help lists texel's own options; a command's go after it)";
    }
    for (const CLI::App* sub : app.get_subcommands({}))
      if (sub->check_name(a)) return {};
    return "unknown command '" + a + "' (one of " + command_names + "; texel --help lists them)";
  }
  return {};
}

std::string explain_parse_error(const CLI::ParseError& e, const CLI::App& app, const std::string& command_names) {
  std::string msg = e.what();
  if (const auto nl = msg.find_first_of("\r\n"); nl != std::string::npos) msg.resize(nl);
  std::smatch m;
  if (std::regex_match(msg, m, std::regex("Could not convert: (\\S+) = (.*)")))
    return conversion(m[1], m[2], app);
  if (std::regex_match(msg, m, std::regex("(\\S+): At Most 1 required but received ([0-9]+)")))
    return std::string(m[1]) + " is given " + std::string(m[2]) + " times: give it once";
  if (std::regex_match(msg, m, std::regex("(\\S+): [0-9]+ required \\S+ missing")))
    return std::string(m[1]) + " needs " + what_it_expects(find_option(app, m[1])) + " after it";
  if (msg == "A subcommand is required") return "a command is required: one of " + command_names;
  if (std::regex_match(msg, m, std::regex("The following arguments? (?:was|were) not expected: (.*)"))) {
    // CLI11 lists what is left over last first: shown in the command line's order.
    std::vector<std::string> words;
    std::istringstream in{std::string(m[1])};
    for (std::string w; in >> w;) words.insert(words.begin(), w);
    std::string rest;
    for (const std::string& w : words) rest += (rest.empty() ? "" : " ") + w;
    return (rest.rfind('-', 0) == 0 ? "unknown option or misplaced value: " : "unexpected argument: ") + rest;
  }
  return msg;
}

std::string empty_value_error(const CLI::App& app) {
  std::vector<const CLI::App*> apps = {&app};
  for (const CLI::App* sub : app.get_subcommands()) apps.push_back(sub);
  for (const CLI::App* a : apps)
    for (const CLI::Option* o : a->get_options()) {
      if (o->get_type_size() == 0 || o->count() == 0) continue;  // flags; options not given
      const std::string name = o->get_name(false, true).empty() ? o->get_name() : o->get_name(false, true);
      for (const std::string& r : o->results()) {
        if (r.empty()) return name + ": needs " + what_it_expects(o) + ", got ''";
        // CLI11 reads 010 as octal 8 and 0x10 as 16, where every other number texel reads
        // (--view scan:010, the option lists) is decimal: refused rather than read differently.
        if (is_integer_type(o->get_type_name()) && std::regex_match(r, leading_zero()))
          return name + ": expected " + what_it_expects(o) + " in decimal digits without a leading 0, got '" + r + "'";
      }
    }
  return {};
}

}  // namespace texel::app
