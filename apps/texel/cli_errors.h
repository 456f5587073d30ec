#pragma once
// CLI11's parse errors in texel's words: which option, what was wrong with the value, what it
// expects ("--width: expected an integer, got '1e3'" rather than "Could not convert: --width = 1e3").
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace texel::app {

// Before parsing, the arguments up to the command (args: argv without the program): an unknown
// option there is named as such ("texel --bogus": CLI11 says a command is required; "texel -x info":
// it blames info), and so is an unknown command. One line (no "error:" prefix), or empty.
std::string top_level_error(const CLI::App& app, const std::vector<std::string>& args, const std::string& command_names);

// One line (no "error:" prefix) for a parse error of `app` or of its parsed subcommand.
std::string explain_parse_error(const CLI::ParseError& e, const CLI::App& app, const std::string& command_names);

// After a successful parse: an option given an empty value ("--alpha ''", an unset shell
// variable) is refused, since CLI11 reads it as 0 or as "not given", and so is an integer with a
// leading 0 (CLI11 reads 010 as octal, 0x10 as hex). The message, or empty.
std::string empty_value_error(const CLI::App& app);

}  // namespace texel::app
