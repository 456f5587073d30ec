#pragma once
// Each subcommand registers its options on the app and returns the function that runs it.
// Subcommands only parse options and call the library.
#include <functional>

#include <CLI/CLI.hpp>

namespace texel::app {

struct Global {
  int verbosity = 0;
};

using Runner = std::function<int()>;

// For options held in unsigned integers: CLI11 would wrap "-1" around to 2^64 - 1; this refuses
// it as given ("--fix-scan: must be >= 0, got -1").
inline CLI::Validator non_negative() {
  return CLI::Validator(
      [](std::string& v) -> std::string {
        const auto first = v.find_first_not_of(" \t");
        return first != std::string::npos && v[first] == '-' ? "must be >= 0, got " + v : std::string();
      },
      "", "NON-NEGATIVE");
}

Runner add_info(CLI::App& app, Global& g);
Runner add_convert(CLI::App& app, Global& g);
Runner add_export(CLI::App& app, Global& g);
Runner add_render(CLI::App& app, Global& g);
Runner add_synth(CLI::App& app, Global& g);
Runner add_eval(CLI::App& app, Global& g);
Runner add_bench(CLI::App& app, Global& g);
Runner add_view(CLI::App& app, Global& g);
Runner add_demo(CLI::App& app, Global& g);
Runner add_register(CLI::App& app, Global& g);

}  // namespace texel::app
