#pragma once
// CLI11's parse errors in texel's words: which option, what was wrong with the value, what it
// expects ("--width: expected an integer, got '1e3'" rather than "Could not convert: --width = 1e3").
#include <string>

#include <CLI/CLI.hpp>

namespace texel::app {

// One line (no "error:" prefix) for a parse error of `app` or of its parsed subcommand.
std::string explain_parse_error(const CLI::ParseError& e, const CLI::App& app, const std::string& command_names);

// After a successful parse: an option given an empty value ("--alpha ''", an unset shell
// variable) is refused, since CLI11 reads it as 0 or as "not given". The message, or empty.
std::string empty_value_error(const CLI::App& app);

}  // namespace texel::app
