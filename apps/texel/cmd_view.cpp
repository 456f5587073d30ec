// texel view: the interactive viewer (GLFW window + Dear ImGui panel) on the same renderer.
#include "commands.h"

#include <fmt/format.h>

#include "render_options.h"
#include "texel/gpu/context.h"
#include "texel/core/error.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"
#include "texel/view/viewer.h"

namespace texel::app {

Runner add_view(CLI::App& app, Global&) {
  struct Opts {
    std::string dataset, screenshot, script, stats;
    view::ViewerOptions v;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("DATASET", o->dataset, "Dataset folder or transforms.json")->required();
  app.add_option("--view", o->v.initial_view, "Start at scan:K or test:K (0-based); default frames the whole model");
  app.add_option("--width", o->v.width, "Window width, 64..16384")->capture_default_str();
  app.add_option("--height", o->v.height, "Window height, 64..16384")->capture_default_str();
  app.add_flag("--hide-ui", o->v.hide_ui, "Hide the panel (H toggles it)");
  app.add_option("--screenshot", o->screenshot,
                 "Save the run's last frame (the --frames N'th, 3 by default; with --script, the script's quit, "
                 "--frames N's, or the first still frame after its last action) as this PNG/JPEG and exit")
      ->check(non_empty());
  app.add_option("--frames", o->v.frames, "Render this many frames, then exit (0 = until closed)")
      ->check(non_negative());
  app.add_option("--script", o->script, "A JSON script of timed actions (camera moves, mode changes, screenshots)")->check(non_empty());
  app.add_option("--moving-scale", o->v.moving_scale, "Resolution scale while the camera moves (1 = full)")
      ->capture_default_str()->check(finite_in(0.1, 1.0));
  app.add_option("--moving-target-ms", o->v.moving_target_ms,
                 fmt::format("While moving, lower the resolution scale (to {}), then draw fewer scans (to {}), "
                             "until whole frames take about this long (0 = fixed --moving-scale, all scans)",
                             view::kMinMovingScale, view::kMinMovingScans))
      ->capture_default_str()->check(finite_in(0.0, 10000.0));
  app.add_option("--stats", o->stats, "Write frame times as JSON on exit")->check(non_empty());
  auto args = add_render_options(app, {true, render::Mode::Blend});
  return [o, args] {
    // Worded as render's size check, with the window's own lower bound.
    for (const auto& [flag, v] : {std::pair<const char*, int>{"--width", o->v.width}, {"--height", o->v.height}})
      if (v < 64 || v > 16384) throw Error(fmt::format("{} must be in 64..16384, got {}", flag, v));
    gpu::tune_allocator_for_rendering();
    o->v.render = render_options(*args);
    o->v.screenshot = o->screenshot;
    o->v.script = o->script;
    o->v.stats = o->stats;
    // With a script the run ends at its quit, or once it has run out (run_viewer).
    if (!o->screenshot.empty() && o->v.frames == 0 && o->script.empty()) o->v.frames = 3;
    // Output paths are checked before a window opens, so a bad one costs nothing and leaves nothing.
    if (!o->screenshot.empty()) {
      check_output_file(o->screenshot);
      check_color_output_name(o->screenshot);
    }
    for (const std::string* out : {&o->screenshot, &o->stats})
      if (!out->empty() && !o->script.empty() && same_output(*out, o->script))
        fail(*out, "names the --script file, which would be replaced: choose another name");
    if (!o->stats.empty()) {
      check_output_file(o->stats);
      if (!o->screenshot.empty() && same_output(o->screenshot, o->stats))
        fail(o->stats, "--screenshot and --stats name the same file (" + o->screenshot + ")");
    }
    const TexelModel model = load_dataset(o->dataset);
    if (!o->screenshot.empty()) check_output_not_input(model, o->screenshot, "--screenshot");
    if (!o->stats.empty()) check_output_not_input(model, o->stats, "--stats");
    return view::run_viewer(model, o->v);
  };
}

}  // namespace texel::app
