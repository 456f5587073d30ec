// texel bench: load / upload / tessellation times, GPU memory and frame times (texel/eval/bench.h).
#include <cstdio>
#include <sstream>

#include "commands.h"
#include "render_options.h"
#include "texel/io/json_write.h"
#include "texel/core/error.h"
#include "texel/eval/bench.h"
#include "texel/io/atomic_file.h"

namespace texel::app {

Runner add_bench(CLI::App& app, Global&) {
  struct Opts {
    std::string dataset, json, modes = "default,best,blend";
    eval::BenchOptions b;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("DATASET", o->dataset, "Dataset folder or transforms.json")->required();
  app.add_option("--view", o->b.view, "scan:K or test:K (default: test:0 when there are test views, else scan:0)");
  app.add_option("--width", o->b.width,
                 "Frame width (keeps the vertical field of view; 0 = the view's, or from --height at the view's aspect)");
  app.add_option("--height", o->b.height, "Frame height (0 = the view's, or from --width at the view's aspect)");
  app.add_option("--frames", o->b.frames,
                 fmt::format("Timed frames per mode and compositor (median reported), 1..{}", eval::BenchOptions::kMaxFrames))
      ->capture_default_str();
  app.add_option("--warmup", o->b.warmup, fmt::format("Untimed frames before timing, 0..{}", eval::BenchOptions::kMaxWarmup))
      ->capture_default_str();
  app.add_option("--modes", o->modes, "Comma-separated modes to time")->capture_default_str();
  app.add_option("--json", o->json, "Write the figures as JSON to FILE ('-' = stdout)")->check(non_empty());
  app.add_flag("--no-lod-compare", [o](std::int64_t) { o->b.lod_compare = false; },
               "Skip timing every mode again at full resolution");
  app.add_option("--dolly", o->b.dolly, "Move the view back: distance to the scene centre times this (>= 1)")
      ->capture_default_str();
  auto args = add_render_options(app, {.with_mode = false});
  return [o, args] {
    o->b.render = render_options(*args);
    if (!o->json.empty() && o->json != "-") check_output_file(o->json);  // before the (long) run
    o->b.json_out = o->json;  // and, once the dataset is loaded, not one of its files
    o->b.modes = parse_mode_list(o->modes);
    const nlohmann::ordered_json j = eval::run_bench(o->dataset, o->b);
    std::fputs(eval::format_bench(j).c_str(), stderr);
    if (o->json == "-") std::printf("%s\n", report_json_text(j).c_str());
    else if (!o->json.empty()) write_file_atomic(o->json, report_json_text(j) + "\n");
    return 0;
  };
}

}  // namespace texel::app
