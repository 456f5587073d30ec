// texel render: one view of a model to a PNG (and optionally its z-depth to EXR).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "commands.h"
#include "render_options.h"
#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/gpu/context.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"
#include "texel/render/renderer.h"
#include "texel/render/view_math.h"
#include "texel/render/view_select.h"

namespace texel::app {

Runner add_render(CLI::App& app, Global&) {
  struct Opts {
    std::string dataset, out, depth_out, view = "scan:0", camera;
    int width = 0, height = 0;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("DATASET", o->dataset, "Dataset folder or transforms.json")->required();
  app.add_option("--out", o->out,
                 "Output image: PNG (RGBA, straight alpha: 0 where no scan covers), or by its extension JPEG, BMP (RGB) "
                 "or TIFF (RGBA)")
      ->required();
  app.add_option("--view", o->view, "scan:K (scan K's colour camera) or test:K (a test view), 0-based")
      ->capture_default_str();
  app.add_option("--camera", o->camera,
                 "JSON file holding one frame object (transform_matrix + intrinsics keys) to render from")
      ->check(non_empty())
      ->excludes(app.get_option("--view"));
  app.add_option("--width", o->width,
                 "Output width (keeps the vertical field of view; 0 = the view's, or from --height at the view's aspect)");
  app.add_option("--height", o->height, "Output height (0 = the view's, or from --width at the view's aspect)");
  app.add_option("--depth-out", o->depth_out, "Also write the z-depth (metres, 0 = uncovered) of the surface shown as float EXR")->check(non_empty());
  auto args = add_render_options(app);
  return [o, args] {
    gpu::tune_allocator_for_rendering();
    const render::RenderOptions opts = render_options(*args);
    warn_unused_options(opts, {opts.mode});
    // Refuse bad output paths before the (possibly long) load and render.
    check_output_file(o->out);
    check_color_output_name(o->out);
    if (!o->depth_out.empty()) {
      check_output_file(o->depth_out);
      if (same_output(o->out, o->depth_out))
        fail(o->depth_out, "--out and --depth-out name the same file (" + o->out + ")");
      if (const std::string ext = std::filesystem::path(o->depth_out).extension().string();
          !ext.empty() && ext != ".exr" && ext != ".EXR")
        fail(o->depth_out, "--depth-out writes OpenEXR (float metres): name it .exr, not '" + ext + "'");
    }
    const TexelModel model = load_dataset(o->dataset);
    check_output_not_input(model, o->out, "--out");
    if (!o->depth_out.empty()) check_output_not_input(model, o->depth_out, "--depth-out");
    render::check_exclusions(model, opts.exclude_scans);
    // A camera file without a size of its own takes the render's (--width x --height).
    CameraView view = o->camera.empty() ? render::select_view(model, o->view)
                                        : load_camera_json(o->camera, o->width, o->height);
    if (!o->camera.empty() && o->width == 0 && o->height == 0 &&
        (view.intrinsics.w > 16384 || view.intrinsics.h > 16384))
      failf(o->camera, "the camera is {}x{}, beyond the render limit of 16384: give --width or --height",
            view.intrinsics.w, view.intrinsics.h);
    view = render::resize_view(view, o->width, o->height);
    auto ctx = gpu::create_headless_context();
    render::Renderer renderer(*ctx, model);
    const render::RenderResult r = renderer.render(view, opts);
    spdlog::info("rendered {}x{} {} ({}) in {:.1f} ms", view.intrinsics.w, view.intrinsics.h,
                 render::to_string(opts.mode), render::to_string(opts.compositor), r.gpu_ms);
    // An image of only background is written as asked, but rarely what was meant (a camera
    // looking away from the model, or far beyond it).
    bool covered = false;
    for (int y = 0; y < r.rgba.h && !covered; ++y)
      for (int x = 0; x < r.rgba.w && !covered; ++x) covered = r.rgba.at(x, y, 3) > 0;
    if (!covered) spdlog::warn("{}: no scan covers any pixel of this view: the image is all background", o->out);
    // Both outputs are written to temporaries first and put in place only when both succeeded,
    // so a failure leaves neither (and any older files stay as they were).
    StagedFile png(o->out, encode_color_for(o->out, color_output_keeps_alpha(o->out)
                                                        ? r.rgba
                                                        : render::over_background(r.rgba, opts.background)));
    std::optional<StagedFile> exr;
    if (!o->depth_out.empty()) exr.emplace(o->depth_out, encode_exr(r.depth));
    commit_together({&png, exr ? &*exr : nullptr});
    return 0;
  };
}

}  // namespace texel::app
