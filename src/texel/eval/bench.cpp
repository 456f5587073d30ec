#include "texel/eval/bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include <epoxy/gl.h>
#include <fmt/format.h>

#include "texel/core/plural.h"
#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/gpu/context.h"
#include "texel/io/dataset.h"
#include "texel/eval/evaluate.h"
#include "texel/eval/metrics.h"
#include "texel/io/image_io.h"
#include "texel/model/free_space.h"
#include "texel/model/tessellate.h"
#include "texel/render/compositor.h"
#include "texel/render/view_select.h"

namespace texel::eval {
namespace {
// Ordered: modes (and compositors) are listed in --modes' (and the timing's) order, in the text and the JSON.
using json = nlohmann::ordered_json;
using render::Compositor;
using render::Mode;

// A measure from the bench JSON: NaN where it holds null (nothing to measure, as report.json).
double measure_of(const json& v) { return v.is_number() ? v.get<double>() : std::nan(""); }

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

bool uses_compositor(Mode m) { return m == Mode::Best || m == Mode::Blend; }

// Median frame time after the warm-up frames.
double time_frames(render::Renderer& r, const CameraView& view, const render::RenderOptions& ro,
                   const BenchOptions& opts) {
  for (int i = 0; i < opts.warmup; ++i) r.render(view, ro);
  std::vector<double> t;
  for (int i = 0; i < opts.frames; ++i) t.push_back(r.render(view, ro).gpu_ms);
  return median(t);
}

// What level of detail buys and costs per mode: frame time, triangles, and PSNR against
// full resolution and (where the view has ground truth at this size) against the truth.
json lod_section(render::Renderer& r, const CameraView& view, const json& modes, const BenchOptions& opts) {
  json out = json::object();
  std::optional<ImageU8> gt, gt_mask;
  if (!view.color_path.empty()) {
    try {
      ImageU8 g = load_color(view.color_path, true);
      if (g.w == view.intrinsics.w && g.h == view.intrinsics.h) {
        gt_mask = alpha_mask(g);
        gt = composite_on_black(g);
      }
    } catch (const Error& e) {
      spdlog::warn("bench: ground truth of {} not usable: {}", view.name, e.what());
    }
  }
  for (Mode m : opts.modes) {
    const json& entry = modes[render::to_string(m)];
    render::RenderOptions ro = opts.render;
    ro.mode = m;
    if (uses_compositor(m)) ro.compositor = *render::parse_compositor(entry["compositor"].get<std::string>());
    const ImageU8 with_lod = composite_on_black(r.render(view, ro).rgba);
    const size_t tri_lod = r.last_frame().triangles;
    ro.lod = false;
    const double full_ms = time_frames(r, view, ro, opts);
    const ImageU8 full = composite_on_black(r.render(view, ro).rgba);
    const double lod_ms = entry["frame_ms"].get<double>();
    json e{{"compositor", entry["compositor"]},
           {"frame_ms", lod_ms},
           {"frame_ms_full", full_ms},
           {"speedup", full_ms / lod_ms},
           {"triangles", tri_lod},
           {"triangles_full", r.last_frame().triangles},
           // Identical images (+inf) count as eval's cap, and say so.
           {"psnr_vs_full", std::min(kPsnrCapDb, psnr(with_lod, full))},
           {"identical_to_full", with_lod.data == full.data}};
    if (gt) {
      const double a = psnr(with_lod, *gt, &*gt_mask), b = psnr(full, *gt, &*gt_mask);
      e["psnr_gt"] = a;
      e["psnr_gt_full"] = b;
      e["cost_db"] = b - a;
    }
    out[render::to_string(m)] = e;
  }
  return out;
}

}  // namespace

void BenchOptions::Check() const {
  // Bounded like the other counts: a typo must not start a run that never ends.
  if (frames < 1 || frames > kMaxFrames) throw Error(fmt::format("--frames must be in 1..{}, got {}", kMaxFrames, frames));
  if (warmup < 0 || warmup > kMaxWarmup) throw Error(fmt::format("--warmup must be in 0..{}, got {}", kMaxWarmup, warmup));
  render::check_render_size(width, height);
  if (modes.empty()) throw Error("--modes: give at least one mode");
  if (!(dolly >= 1 && dolly <= 1000)) throw Error(fmt::format("--dolly must be in [1, 1000], got {}", dolly));
}

double median(std::vector<double> v) {
  TEXEL_CHECK(!v.empty(), "median of nothing");
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

json run_bench(const std::filesystem::path& dataset, const BenchOptions& opts) {
  opts.Check();
  json j;
  j["dataset"] = dataset.string();
  j["texel_version"] = TEXEL_VERSION;

  auto t0 = std::chrono::steady_clock::now();
  const TexelModel model = load_dataset(dataset);
  check_output_not_input(model, opts.json_out, "--json");
  j["load_ms"] = ms_since(t0);
  j["scans"] = model.scans.size();
  render::check_exclusions(model, opts.render.exclude_scans);
  // Each mode's (and compositor's) first frame compiles its shaders and allocates its targets: at
  // --warmup 0 it is timed, and with few frames it decides the median (and the ratios). Said once
  // the input is known good, so that a bad input still gets one error line.
  if (opts.warmup == 0 && opts.frames < 3)
    spdlog::warn("bench: --warmup 0 with {}: the first frame of each mode (shader compilation, allocation) is timed "
                 "and sets the median; use --warmup 1 or more for ratios",
                 opts.frames == 1 ? std::string("1 frame") : fmt::format("{} frames", opts.frames));

  // The CPU reference tessellation (normals, triangles, discontinuity and free-space tests) of
  // every scan; the GPU builds vertices from the range texture, so this is the cost of the CPU
  // paths (export).
  t0 = std::chrono::steady_clock::now();
  size_t tessellated = 0;
  const FreeSpace free_space(model);
  for (const TexelImage& s : model.scans) tessellated += tessellate(s, &free_space).indices.size() / 3;
  j["tessellate_ms"] = ms_since(t0);
  j["triangles"] = tessellated;

  const std::string spec = !opts.view.empty() ? opts.view : render::default_view_spec(model);
  CameraView view = render::resize_view(render::select_view(model, spec), opts.width, opts.height);
  if (opts.dolly > 1) {
    // Back along the view axis, so the scene's centre is `dolly` times as far (scans seen from afar).
    const Vec3d eye = view.world_from_camera.block<3, 1>(0, 3);
    const Vec3d back = view.world_from_camera.block<3, 1>(0, 2);  // +z: behind the camera
    const double d = (model.bounds.center() - eye).norm();
    view.world_from_camera.block<3, 1>(0, 3) = eye + back * (opts.dolly - 1) * d;
    view.color_path.clear();  // the ground truth is of the original pose
  }
  j["dolly"] = opts.dolly;
  // Only a held-out test view has a ground truth; a scan's own image is part of the model.
  if (spec.rfind("test:", 0) != 0) view.color_path.clear();
  j["view"] = spec;
  j["width"] = view.intrinsics.w;
  j["height"] = view.intrinsics.h;
  j["frames"] = opts.frames;

  gpu::tune_allocator_for_rendering();
  auto ctx = gpu::create_headless_context();
  j["gl_renderer"] = ctx->info().renderer;
  t0 = std::chrono::steady_clock::now();
  render::Renderer renderer(*ctx, model);
  glFinish();
  j["upload_ms"] = ms_since(t0);
  json per_scan = json::array();
  size_t total = 0;
  for (size_t k = 0; k < model.scans.size(); ++k) {
    per_scan.push_back(renderer.gpu_bytes(k));
    total += renderer.gpu_bytes(k);
  }
  j["gpu_bytes"] = {{"total", total}, {"per_scan", per_scan}};

  json modes = json::object();
  Progress progress("bench", opts.modes.size() * 2);
  for (Mode m : opts.modes) {
    json comps = json::object(), lists, layers, skipped = json::object();
    std::optional<render::FrameStats> timed;  // the last frame timed (auto's choice is made from it)
    size_t triangles = 0, covered = 0;
    int scans_drawn = 0;
    double walk_cells = 0;
    double best_ms = 0;
    std::string best_name;
    // auto (the default) times every compositor and reports the one it would pick; an explicit
    // --compositor times only that one.
    const bool all = opts.render.compositor == Compositor::Auto;
    const std::vector<Compositor> tried =
        !uses_compositor(m) ? std::vector<Compositor>{opts.render.compositor}
        : all               ? std::vector<Compositor>{Compositor::Projective, Compositor::Passes, Compositor::Lists}
                            : std::vector<Compositor>{opts.render.compositor};
    for (Compositor c : tried) {
      render::RenderOptions ro = opts.render;
      ro.mode = m;
      ro.compositor = c;
      try {
        render::check_options(ro);
      } catch (const Error& e) {
        if (!uses_compositor(m)) throw;
        spdlog::info("bench: {} / {} skipped: {}", render::to_string(m), render::to_string(c), e.what());
        continue;
      }
      double med = 0;
      try {
        med = time_frames(renderer, view, ro, opts);
      } catch (const DoesNotFit& e) {
        // auto times the lists as one candidate: one that does not fit (--list-budget, the GPU's
        // memory or buffer limits) is not run, and said so; auto never picks it (render's frame
        // goes on with projective or passes). An explicit --compositor lists is an error, as in render.
        // Any other failure (a shader that does not compile or link, a GL error) fails the bench.
        if (!(all && c == Compositor::Lists && uses_compositor(m))) throw;
        skipped[render::to_string(c)] = e.what();
        spdlog::info("bench: {} / {} not run: {}", render::to_string(m), render::to_string(c), e.what());
        continue;
      }
      // xray always composites on the fragment lists, whatever --compositor says.
      const bool on_lists = m == Mode::Xray || (c == Compositor::Lists && uses_compositor(m));
      const std::string name = uses_compositor(m) ? render::to_string(c) : m == Mode::Xray ? "lists" : "none";
      comps[name] = med;
      const render::FrameStats& st = renderer.last_frame();
      timed = st;
      if (on_lists) {
        const double px = double(view.intrinsics.w) * view.intrinsics.h;
        lists = {{"frame_ms", med},
                 {"nodes", st.list_nodes},
                 {"nodes_per_pixel", st.list_nodes / px},
                 {"bytes", st.list_bytes},
                 {"bytes_per_pixel", st.list_bytes / px},
                 {"max_fragments", st.list_max_fragments}};
      }
      if (c == Compositor::Passes && uses_compositor(m)) {
        const double px = double(view.intrinsics.w) * view.intrinsics.h;
        layers = {{"one_geometry_pass", st.layers_fit}, {"bytes", st.layer_bytes}, {"bytes_per_pixel", st.layer_bytes / px}};
      }
      triangles = st.triangles;
      covered = st.covered_samples;
      scans_drawn = st.scans_drawn;
      walk_cells = st.walk_cells;
      if (best_name.empty() || med < best_ms) best_ms = med, best_name = name;
      spdlog::info("bench: {} / {}: {:.2f} ms (median of {})", render::to_string(m), name, med, opts.frames);
    }
    progress.step(2);
    modes[render::to_string(m)] = {{"frame_ms", best_ms},   {"compositor", best_name}, {"compositors", comps},
                                   {"triangles", triangles}, {"scans_drawn", scans_drawn},
                                   {"covered_samples", covered}, {"walk_cells", walk_cells}};
    if (!uses_compositor(m)) {  // counted by the compositing modes' colour pass only
      modes[render::to_string(m)]["covered_samples"] = nullptr;
      modes[render::to_string(m)]["walk_cells"] = nullptr;
    }
    if (!lists.is_null()) modes[render::to_string(m)]["lists"] = lists;
    if (!layers.is_null()) modes[render::to_string(m)]["passes_layers"] = layers;
    if (!skipped.empty()) modes[render::to_string(m)]["not_run"] = skipped;  // compositor: why
    if (uses_compositor(m) && timed)  // what --compositor auto (the default) runs for this frame
      modes[render::to_string(m)]["auto"] = render::to_string(render::choose_compositor(*timed));
  }
  // Ratios to default from this run; default is measured even when not asked for.
  double default_ms = 0;
  if (modes.contains("default")) {
    default_ms = modes["default"]["frame_ms"].get<double>();
  } else {
    render::RenderOptions ro = opts.render;
    ro.mode = Mode::Default;
    default_ms = time_frames(renderer, view, ro, opts);
    j["default_frame_ms"] = default_ms;
  }
  for (auto& [name, m] : modes.items()) {
    m["ratio_to_default"] = m["frame_ms"].get<double>() / default_ms;
    // What a user gets without --compositor: the time of the compositor auto picks.
    if (m.contains("auto") && m["compositors"].contains(m["auto"].get<std::string>()))
      m["auto_ratio_to_default"] = m["compositors"][m["auto"].get<std::string>()].get<double>() / default_ms;
  }
  j["modes"] = modes;
  if (opts.render.lod && opts.lod_compare) j["lod"] = lod_section(renderer, view, modes, opts);
  return j;
}

std::string format_bench(const json& j) {
  std::string s = fmt::format("{}: {}, {} on {}x{} ({})\n", j["dataset"].get<std::string>(),
                              counted(j["scans"].get<size_t>(), "scan"), j["view"].get<std::string>(), j["width"].get<int>(),
                              j["height"].get<int>(), j["gl_renderer"].get<std::string>());
  s += fmt::format("load {:.1f} ms, tessellate {:.1f} ms (CPU), upload {:.1f} ms, GPU memory {:.2f} MiB\n",
                   j["load_ms"].get<double>(), j["tessellate_ms"].get<double>(), j["upload_ms"].get<double>(),
                   j["gpu_bytes"]["total"].get<double>() / (1 << 20));
  // The ratios' denominator, timed even when --modes leaves default out: shown, so they can be checked.
  if (j.contains("default_frame_ms"))
    s += fmt::format("{:<12} {:8.2f} ms  (not in --modes: timed for the ratios only)\n", "default",
                     j["default_frame_ms"].get<double>());
  for (const auto& [name, m] : j["modes"].items()) {
    std::string comps;
    for (const auto& [c, ms] : m["compositors"].items()) comps += fmt::format(" {} {:.2f}", c, ms.get<double>());
    std::string picks;
    if (m.contains("auto_ratio_to_default"))
      picks = fmt::format(", auto runs {} (x{:.2f} default)", m["auto"].get<std::string>(),
                          m["auto_ratio_to_default"].get<double>());
    else if (m.contains("auto"))
      picks = fmt::format(", auto runs {}", m["auto"].get<std::string>());
    s += fmt::format("{:<12} {:8.2f} ms  x{:.2f} default  ({} ms), {} triangles{}\n", name, m["frame_ms"].get<double>(),
                     m["ratio_to_default"].get<double>(), comps.substr(1), m.value("triangles", size_t{0}), picks);
    if (m.contains("passes_layers"))
      s += fmt::format("{:<12} passes: {}, layers {:.1f} bytes / pixel\n", "",
                       m["passes_layers"]["one_geometry_pass"].get<bool>() ? "one geometry pass"
                                                                           : "front pass, then layers in batches",
                       m["passes_layers"]["bytes_per_pixel"].get<double>());
    if (m.contains("lists"))
      s += fmt::format("{:<12} lists: {:.2f} fragments / pixel, {:.1f} bytes / pixel, at most {} in one supersample\n", "",
                       m["lists"]["nodes_per_pixel"].get<double>(), m["lists"]["bytes_per_pixel"].get<double>(),
                       m["lists"]["max_fragments"].get<size_t>());
    if (m.contains("not_run"))
      for (const auto& [c, why] : m["not_run"].items())
        s += fmt::format("{:<12} {}: not run: {}\n", "", c, why.get<std::string>());
  }
  if (j.contains("lod"))
    for (const auto& [name, e] : j["lod"].items()) {
      s += fmt::format("LOD {:<8} {:8.2f} ms vs {:.2f} ms full (x{:.2f}), {} vs {} triangles, {} vs full", name,
                       e["frame_ms"].get<double>(), e["frame_ms_full"].get<double>(), e["speedup"].get<double>(),
                       e["triangles"].get<size_t>(), e["triangles_full"].get<size_t>(),
                       e.value("identical_to_full", false) ? std::string("identical")
                                                            : fmt::format("{:.2f} dB", e["psnr_vs_full"].get<double>()));
      if (e.contains("cost_db"))
        s += fmt::format("; vs truth {} (full {}, cost {})", format_measure(measure_of(e["psnr_gt"]), 2, "dB"),
                         format_measure(measure_of(e["psnr_gt_full"]), 2), format_measure(measure_of(e["cost_db"]), 2, "dB"));
      s += "\n";
    }
  return s;
}

}  // namespace texel::eval
