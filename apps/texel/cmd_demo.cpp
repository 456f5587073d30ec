// texel demo: synthesise the built-in room, render every mode at a held-out view, measure them.
#include <cstdio>

#include "commands.h"
#include "texel/eval/demo.h"
#include "texel/gpu/context.h"

namespace texel::app {

Runner add_demo(CLI::App& app, Global&) {
  struct Opts {
    std::string out = "out/demo";
    uint64_t seed = 1;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("--out", o->out, "Output folder: scene/, eval/ and demo.png, each replaced atomically (an existing folder must be empty or an earlier demo's)")->capture_default_str();
  app.add_option("--seed", o->seed, "Synthesis seed")->check(non_negative())->capture_default_str();
  return [o] {
    gpu::tune_allocator_for_rendering();
    const eval::DemoResult r = eval::run_demo(o->out, o->seed);
    std::printf("texel demo: the built-in room, %zu scans, held-out view test:0\n\n%s\nwrote %s (ground truth | each mode)\n"
                "      %s (the full report), %s (the dataset: try texel view on it)\n",
                r.scans, eval::demo_table(r.eval).c_str(), r.picture.c_str(),
                r.report.c_str(), r.scene.c_str());
    return 0;
  };
}

}  // namespace texel::app
