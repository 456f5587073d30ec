// texel eval: fidelity of a model's renders against ground truth (texel/eval/evaluate.h).
#include <algorithm>
#include <cstdio>
#include <sstream>

#include "commands.h"
#include "stdout_check.h"
#include "render_options.h"
#include "texel/io/json_write.h"
#include "texel/core/error.h"
#include "texel/core/plural.h"
#include "texel/core/log.h"
#include "texel/eval/evaluate.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"

namespace texel::app {

Runner add_eval(CLI::App& app, Global&) {
  struct Opts {
    std::string dataset, modes = "default,best,blend", protocol, out = "eval";
    int every = 1;
    bool ablate = false, no_images = false, json = false;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("DATASET", o->dataset, "Dataset folder or transforms.json")->required();
  app.add_option("--modes", o->modes, "Comma-separated modes to evaluate")->capture_default_str();
  app.add_option("--protocol", o->protocol,
                 "test-views (ground-truth views; default when transforms_test.json exists) | leave-one-out")
      ->check(non_empty());
  app.add_option("--every", o->every, "Evaluate every N-th view (or scan)")->capture_default_str();
  app.add_option("--out", o->out, "Report folder (replaced atomically)")->capture_default_str();
  app.add_flag("--ablate", o->ablate, "Re-run best/blend with each reliability term off in turn");
  app.add_flag("--no-images", o->no_images, "Write report.json and report.md only");
  app.add_flag("--json", o->json, "Also print report.json on stdout");
  auto args = add_render_options(app, {.with_mode = false});
  return [o, args] {
    eval::EvalOptions e;
    e.render = render_options(*args);
    e.modes = parse_mode_list(o->modes);
    if (!o->protocol.empty()) {
      e.protocol = eval::parse_protocol(o->protocol);
      if (!e.protocol) throw Error(fmt::format("--protocol: expected test-views or leave-one-out, got '{}'", o->protocol));
    }
    e.every = o->every;
    e.ablate = o->ablate;
    if (e.ablate && std::find(e.modes.begin(), e.modes.end(), render::Mode::Best) == e.modes.end() &&
        std::find(e.modes.begin(), e.modes.end(), render::Mode::Blend) == e.modes.end())
      spdlog::warn("--ablate ablates best and blend, and --modes has neither: both are rendered for the ablation table only");
    std::vector<render::Mode> rendered = e.modes;  // with what --ablate renders
    if (e.ablate)
      for (render::Mode m : {render::Mode::Best, render::Mode::Blend})
        if (std::find(rendered.begin(), rendered.end(), m) == rendered.end()) rendered.push_back(m);
    warn_unused_options(e.render, rendered);
    e.images = !o->no_images;
    check_output_folder(o->out, {.marker = "report.json", .input = o->dataset});  // before the load
    const TexelModel model = load_dataset(o->dataset);
    // --json goes out before the folder is committed: if stdout cannot take it (a full disk), the
    // command fails and leaves no report behind.
    const eval::EvalReport r = eval::evaluate_to_dir(model, e, o->out, [&](const eval::EvalReport& rep) {
      if (o->json) print_to_stdout_checked(report_json_text(eval::report_json(rep)) + "\n");
    });
    for (const eval::ModeSummary& s : r.summary) std::fprintf(stderr, "%s\n", eval::summary_line(s).c_str());
    std::fprintf(stderr, "wrote %s/report.md\n", o->out.c_str());
    return 0;
  };
}

}  // namespace texel::app
