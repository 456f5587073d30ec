// texel render: one view of a model to a PNG (and optionally its z-depth to EXR).
#include <cstdio>

#include "commands.h"
#include "render_options.h"
#include "texel/core/log.h"
#include "texel/gpu/context.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"
#include "texel/render/renderer.h"
#include "texel/render/view_select.h"

namespace texel::app {

Runner add_render(CLI::App& app, Global&) {
  struct Opts {
    std::string dataset, out, depth_out, view = "scan:0", camera;
    int width = 0, height = 0;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("DATASET", o->dataset, "Dataset folder or transforms.json")->required();
  app.add_option("--out", o->out, "Output PNG (RGBA, straight alpha: 0 where no scan covers)")->required();
  app.add_option("--view", o->view, "scan:K (scan K's colour camera) or test:K (a test view), 0-based")
      ->capture_default_str();
  app.add_option("--camera", o->camera, "A JSON frame object (transform_matrix + intrinsics) to render from")
      ->excludes(app.get_option("--view"));
  app.add_option("--width", o->width, "Output width (keeps the vertical field of view)");
  app.add_option("--height", o->height, "Output height");
  app.add_option("--depth-out", o->depth_out, "Also write the z-depth (metres, 0 = uncovered) as float EXR");
  auto args = add_render_options(app);
  return [o, args] {
    gpu::tune_allocator_for_rendering();
    const render::RenderOptions opts = render_options(*args);
    const TexelModel model = load_dataset(o->dataset);
    CameraView view = o->camera.empty() ? render::select_view(model, o->view) : load_camera_json(o->camera);
    view = render::resize_view(view, o->width, o->height);
    auto ctx = gpu::create_headless_context();
    render::Renderer renderer(*ctx, model);
    const render::RenderResult r = renderer.render(view, opts);
    spdlog::info("rendered {}x{} {} ({}) in {:.1f} ms", view.intrinsics.w, view.intrinsics.h,
                 render::to_string(opts.mode), render::to_string(opts.compositor), r.gpu_ms);
    save_png(o->out, r.rgba);
    if (!o->depth_out.empty()) save_exr(o->depth_out, r.depth);
    return 0;
  };
}

}  // namespace texel::app
