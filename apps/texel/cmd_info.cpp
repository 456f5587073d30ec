#include <cstdio>

#include "commands.h"
#include "texel/io/json_write.h"
#include "texel/io/dataset.h"
#include "texel/io/dataset_info.h"
#include "texel/render/gpu_report.h"

namespace texel::app {

Runner add_info(CLI::App& app, Global&) {
  struct Opts {
    std::string dataset, trajectory;
    bool json = false, gpu = false;
    render::GpuFrame frame;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("DATASET", o->dataset, "Dataset folder or transforms.json")->required();
  app.add_flag("--json", o->json, "Print a JSON object on stdout (scans, test_views, bounds)");
  app.add_option("--trajectory", o->trajectory, "Redwood: the trajectory .log to use");
  CLI::Option* gpu = app.add_flag(
      "--gpu", o->gpu, "Upload the scans and report GPU memory per scan, the device's limits and a frame's targets and layers");
  // The frame's options mean nothing without --gpu: CLI11 refuses them alone ("... requires --gpu").
  app.add_option("--view", o->frame.view, "--gpu: the frame's view, scan:K or test:K (default: test:0 when there are "
                                          "test views, else scan:0)")->needs(gpu);
  app.add_option("--width", o->frame.width,
                 "--gpu: frame width (keeps the vertical field of view; 0 = the view's, or from --height at its aspect)")
      ->needs(gpu);
  app.add_option("--height", o->frame.height, "--gpu: frame height (0 = the view's, or from --width at its aspect)")
      ->needs(gpu);
  app.add_option("--samples", o->frame.samples, "--gpu: anti-aliasing samples per pixel: 1, 4, 9 or 16")
      ->capture_default_str()->needs(gpu);
  app.add_option("--layer-budget", o->frame.layer_budget_mib, "--gpu: passes' per-scan layer memory limit, MiB")
      ->capture_default_str()->needs(gpu);
  return [o] {
    LoadOptions lo;
    if (!o->trajectory.empty()) lo.trajectory = o->trajectory;
    const TexelModel m = load_dataset(o->dataset, lo);
    const auto info = describe_model(m);
    if (o->gpu) {
      auto g = render::describe_gpu(m, o->frame);
      if (o->json) {
        // Everything plain --json prints, too: the GPU's figures are added to it, per scan.
        for (auto it = info.begin(); it != info.end(); ++it)
          if (!g.contains(it.key())) g[it.key()] = it.value();
        for (size_t i = 0; i < g["scans"].size() && i < info["scans"].size(); ++i)
          for (auto it = info["scans"][i].begin(); it != info["scans"][i].end(); ++it)
            if (!g["scans"][i].contains(it.key())) g["scans"][i][it.key()] = it.value();
        std::printf("%s\n", report_json_text(g).c_str());
      } else {
        std::fputs(render::format_gpu_description(g).c_str(), stdout);
      }
      return 0;
    }
    if (o->json) std::printf("%s\n", report_json_text(info).c_str());
    else std::fputs(format_model_description(info).c_str(), stdout);
    return 0;
  };
}

}  // namespace texel::app
