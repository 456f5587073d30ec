#pragma once
// Each subcommand registers its options on the app and returns the function that runs it.
// Subcommands only parse options and call the library.
#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <string>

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
        if (first != std::string::npos && v[first] == '-') return "must be >= 0, got " + v;
        // Beyond 64 bits CLI11's conversion saturates silently (--seed 1e20 digits = 2^64 - 1).
        std::string digits = v.substr(first == std::string::npos ? v.size() : first);
        if (!digits.empty() && digits[0] == '+') digits.erase(0, 1);
        digits.erase(0, std::min(digits.find_first_not_of('0'), digits.size() - 1));
        const std::string max = "18446744073709551615";
        if (!digits.empty() && digits.find_first_not_of("0123456789") == std::string::npos &&
            (digits.size() > max.size() || (digits.size() == max.size() && digits > max)))
          return v + " is beyond the largest value, " + max;
        return std::string();
      },
      "", "NON-NEGATIVE");
}

// A file or folder name, which may not be empty: an option given as '' is refused rather than
// read as "not given".
inline CLI::Validator non_empty() {
  return CLI::Validator([](std::string& v) -> std::string { return v.empty() ? "needs a name, got ''" : std::string(); },
                        "", "NON-EMPTY");
}

// A number in [lo, hi]: CLI::Range lets NaN through (every comparison with it is false) and
// prints its bounds with all their digits; this refuses NaN and infinities by name.
inline CLI::Validator finite_in(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& v) -> std::string {
        double x = 0;
        try {
          size_t used = 0;
          x = std::stod(v, &used);
          if (v.find_first_not_of(" \t", used) != std::string::npos) return "not a number: " + v;
        } catch (const std::exception&) {
          return "not a number: " + v;
        }
        if (!std::isfinite(x)) return "must be a finite number, got " + v;
        if (x < lo || x > hi) {
          std::ostringstream m;
          m << "must be in [" << lo << ", " << hi << "], got " << v;
          return m.str();
        }
        return std::string();
      },
      "", "NUMBER");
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
