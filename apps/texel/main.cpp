// texel: the command-line program. One subcommand per task; see `texel --help`.
#include <cstdio>

#include <iostream>
#include <map>
#include <new>
#include <string>

#include "cli_errors.h"
#include "commands.h"
#include "stdout_check.h"
#include "texel/core/error.h"
#include "texel/core/interrupt.h"
#include "texel/core/log.h"

int main(int argc, char** argv) {
  CLI::App app{"texel: render registered texel images (range + colour scans) as one model"};
  app.set_version_flag("--version", std::string("texel ") + TEXEL_VERSION);
  app.require_subcommand(1);
  texel::app::Global g;
  app.add_flag("-v,--verbose", g.verbosity, "More log output on stderr (-vv for debug)");

  std::map<CLI::App*, texel::app::Runner> runners;
  std::string command_names;  // in --help's order
  auto add = [&](const char* name, const char* help, auto fn) {
    CLI::App* sub = app.add_subcommand(name, help);
    sub->add_flag("-v,--verbose", g.verbosity, "More log output on stderr (-vv for debug)");
    runners[sub] = fn(*sub, g);
    command_names += (command_names.empty() ? "" : ", ") + std::string(name);
  };
  add("info", "Summarise and validate a dataset", texel::app::add_info);
  add("convert", "Convert any supported dataset into the native format", texel::app::add_convert);
  add("export", "Export the tessellated scans as PLY meshes", texel::app::add_export);
  add("render", "Render a view of a model (best / blend reliability ranking) to PNG", texel::app::add_render);
  add("synth", "Synthesise texel images of a scene, with ground-truth views", texel::app::add_synth);
  add("eval", "Measure renders against ground truth (PSNR, SSIM, coverage) and write a report", texel::app::add_eval);
  add("bench", "Time loading, upload and frames per mode and compositor", texel::app::add_bench);
  add("view", "Interactive viewer (GLFW window, Dear ImGui panel)", texel::app::add_view);
  add("demo", "Synthesise the built-in room, render every mode at a held-out view, measure them", texel::app::add_demo);
  add("register", "Refine the scans' registration (point-to-plane ICP + pose graph)", texel::app::add_register);

  // An unknown option before the command, or an unknown command, is named as such.
  if (const std::string e = texel::app::top_level_error(app, {argv + 1, argv + argc}, command_names); !e.empty()) {
    std::fprintf(stderr, "texel: error: %s\n", texel::escape_control(e).c_str());
    return 1;
  }
  // A command-line error is bad input like any other: one line, "texel CMD: error: ...", exit 1.
  auto command_line_error = [&](const std::string& msg) {
    std::string cmd = "texel";
    for (const CLI::App* sub : app.get_subcommands()) cmd += " " + sub->get_name();
    std::fprintf(stderr, "%s: error: %s (%s --help lists the options)\n", cmd.c_str(), texel::escape_control(msg).c_str(),
                 cmd.c_str());
    return 1;
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    return command_line_error(texel::app::explain_parse_error(e, app, command_names));
  }
  if (const std::string empty = texel::app::empty_value_error(app); !empty.empty()) return command_line_error(empty);
  texel::init_logging(g.verbosity);
  texel::install_interrupt_handlers();
  for (auto& [sub, run] : runners) {
    if (!sub->parsed()) continue;
    // Bad input exits 1 with its one-line message; anything else is texel's fault and exits 2.
    // Messages end at their first line break, so a library's multi-line text stays one line.
    const std::string cmd = sub->get_name();
    // Control bytes an input file put in a message (an escape sequence in a pose file) are shown
    // as \xNN, not sent to the terminal.
    auto report = [&](const char* kind, const char* what) {
      std::string msg(what);
      if (const auto nl = msg.find_first_of("\r\n"); nl != std::string::npos) msg.resize(nl);
      std::fprintf(stderr, "texel %s: %s%s\n", cmd.c_str(), kind, texel::escape_control(msg).c_str());
    };
    try {
      const int rc = run();
      // What went to stdout (--json, tables) must have arrived: a full disk is an error.
      if (const auto why = texel::app::stdout_write_error()) {
        report("error: ", why->c_str());
        return 1;
      }
      return rc;
    } catch (const texel::Interrupted& e) {
      report("", e.what());
      return 128 + e.signo();
    } catch (const texel::Error& e) {
      report("error: ", e.what());
      return 1;
    } catch (const texel::InternalError& e) {
      report("", e.what());  // already reads "internal error at FILE:LINE: ..."
      return 2;
    } catch (const std::bad_alloc&) {
      report("error: ", "out of memory");
      return 2;
    } catch (const std::exception& e) {
      report("internal error: ", e.what());
      return 2;
    } catch (...) {
      report("internal error: ", "unknown exception");
      return 2;
    }
  }
  return 0;
}
