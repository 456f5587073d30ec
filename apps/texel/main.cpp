// texel: the command-line program. One subcommand per task; see `texel --help`.
#include <cstdio>
#include <map>

#include "commands.h"
#include "texel/core/error.h"
#include "texel/core/log.h"

int main(int argc, char** argv) {
  CLI::App app{"texel: render registered texel images (range + colour scans) as one model"};
  app.set_version_flag("--version", std::string("texel ") + TEXEL_VERSION);
  app.require_subcommand(1);
  texel::app::Global g;
  app.add_flag("-v,--verbose", g.verbosity, "More log output on stderr (-vv for debug)");

  std::map<CLI::App*, texel::app::Runner> runners;
  auto add = [&](const char* name, const char* help, auto fn) {
    CLI::App* sub = app.add_subcommand(name, help);
    sub->add_flag("-v,--verbose", g.verbosity, "More log output on stderr (-vv for debug)");
    runners[sub] = fn(*sub, g);
  };
  add("info", "Summarise and validate a dataset", texel::app::add_info);
  add("convert", "Convert any supported dataset into the native format", texel::app::add_convert);
  add("export", "Export the tessellated scans as PLY meshes", texel::app::add_export);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  texel::init_logging(g.verbosity);
  for (auto& [sub, run] : runners) {
    if (!sub->parsed()) continue;
    try {
      return run();
    } catch (const texel::Error& e) {
      std::fprintf(stderr, "texel %s: error: %s\n", sub->get_name().c_str(), e.what());
      return 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "texel %s: error: %s\n", sub->get_name().c_str(), e.what());
      return 2;
    }
  }
  return 0;
}
