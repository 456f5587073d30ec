#include <cstdio>

#include "commands.h"
#include "texel/core/plural.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"

namespace texel::app {

Runner add_convert(CLI::App& app, Global&) {
  struct Opts {
    std::string in, out, trajectory;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("IN", o->in, "Dataset in any supported layout")->required();
  app.add_option("OUT", o->out, "Output folder (native format; replaced atomically)")->required();
  app.add_option("--trajectory", o->trajectory, "Redwood: the trajectory .log to use");
  return [o] {
    check_output_folder(o->out, {.marker = "transforms.json", .input = o->in});  // before the load
    LoadOptions lo;
    if (!o->trajectory.empty()) lo.trajectory = o->trajectory;
    const TexelModel m = load_dataset(o->in, lo);
    write_native_dataset(m, o->out);
    std::fprintf(stderr, "wrote %s to %s\n", counted(m.scans.size(), "scan").c_str(), o->out.c_str());
    return 0;
  };
}

}  // namespace texel::app
