#include "texel/render/gpu_report.h"

#include <algorithm>

#include <epoxy/gl.h>
#include <fmt/format.h>

#include "texel/core/plural.h"
#include "texel/gpu/context.h"
#include "texel/gpu/limits.h"
#include "texel/render/frame.h"
#include "texel/render/gpu_scans.h"
#include "texel/render/scan_select.h"
#include "texel/render/view_select.h"

namespace texel::render {

nlohmann::json describe_gpu(const TexelModel& model, const GpuFrame& frame) {
  RenderOptions o;
  o.samples = frame.samples;
  o.layer_budget_mib = frame.layer_budget_mib;
  check_options(o);
  check_render_size(frame.width, frame.height);
  const CameraView view = resize_view(select_view(model, !frame.view.empty() ? frame.view : default_view_spec(model)),
                                      frame.width, frame.height);
  auto ctx = gpu::create_headless_context();
  ctx->make_current();
  const gpu::Limits before = gpu::query_limits();
  const GpuScans scans(model);
  nlohmann::json j;
  j["device"] = {{"renderer", ctx->info().renderer}, {"version", ctx->info().version}, {"egl", ctx->info().egl_device}};
  j["limits"] = gpu::to_json(before);
  j["scans"] = nlohmann::json::array();
  size_t total = 0;
  for (size_t i = 0; i < scans.scan_count(); ++i) {
    const ScanMemory& m = scans.memory(i);
    j["scans"].push_back({{"index", i},
                          {"name", model.scans[i].name},
                          {"bytes", m.total()},
                          {"textures", m.textures},
                          {"triangles", m.triangles},
                          {"triangle_count", m.triangle_count}});
    total += m.total();
  }
  j["total_bytes"] = total;
  // The frame: its targets, and one layer per drawn scan for best / blend (passes, auto) when
  // every scan the view draws (after the renderer's own culling: scan_select.h) fits the budget
  // (and three quarters of the memory free once the targets are allocated); else batches.
  const int w = view.intrinsics.w, h = view.intrinsics.h, ss = samples_per_axis(frame.samples);
  o.mode = Mode::Blend;
  const std::vector<ScanChoice> choice = select_scans(scans.bounds(), view, o, true);
  const auto drawn = static_cast<int>(std::count_if(choice.begin(), choice.end(), [](const ScanChoice& c) { return c.drawn; }));
  // The free memory, queried once: the driver's after the scans' upload.
  const gpu::Limits now = gpu::query_limits();
  const int64_t per_layer = FrameTargets::bytes_per_layer(w, h, ss), targets = FrameTargets::target_bytes(w, h, ss);
  // The renderer asks for its layers (FrameTargets::layers_that_fit) after it has allocated the
  // frame's targets, so the memory it finds free is this less the targets: the layers are counted
  // from that, as the renderer will count them. (The targets themselves are compared with all of it.)
  gpu::Limits after_targets = now;
  if (now.free_bytes) after_targets.free_bytes = std::max<int64_t>(0, *now.free_bytes - targets);
  // What the renderer gets (at least 1: it needs a layer to batch with), and whether one layer
  // really fits the budget, three quarters of that free memory and the texture cap.
  const FrameTargets::LayerFit fit = FrameTargets::fit_layers(w, h, ss, frame.layer_budget_mib, 0, after_targets);
  // The frame's own targets: the renderer refuses them beyond the memory free (gpu::check_fits) or
  // where the driver creates no RGBA32F texture that large (FrameTargets::ensure).
  const nlohmann::json targets_fit_free = now.free_bytes ? nlohmann::json(targets <= *now.free_bytes) : nlohmann::json(nullptr);
  const auto or_null = [](const std::optional<int64_t>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  j["frame"] = {{"view", view.name},
                {"width", w},
                {"height", h},
                {"samples", frame.samples},
                {"target_bytes", targets},
                {"free_bytes", or_null(now.free_bytes)},
                {"free_bytes_after_targets", or_null(after_targets.free_bytes)},  // what layers_fit counts
                {"targets_fit_free", targets_fit_free},
                {"targets_texture_fits", gpu::texture_fits(GL_RGBA32F, w * ss, h * ss)},
                {"layer_bytes_per_scan", per_layer},
                {"layer_budget_mib", frame.layer_budget_mib},
                {"one_layer_fits", fit.one_fits},
                {"one_layer_over", fit.limited_by ? nlohmann::json(fit.limited_by) : nlohmann::json(nullptr)},  // what it exceeds
                {"layers_fit", fit.layers},
                {"scans_drawn", drawn},
                {"one_geometry_pass", drawn > 0 && drawn <= fit.layers}};
  return j;
}

std::string format_gpu_description(const nlohmann::json& j) {
  constexpr double kMiB = 1024.0 * 1024.0;
  std::string s = fmt::format("GPU: {} ({}; {})\n", j["device"]["renderer"].get<std::string>(),
                              j["device"]["version"].get<std::string>(), j["device"]["egl"].get<std::string>());
  const auto& l = j["limits"];
  s += fmt::format("limits: texture {} px, {} array layers, storage block {:.0f} MiB", l["max_texture_size"].get<int>(),
                   l["max_array_layers"].get<int>(), l["max_ssbo_bytes"].get<double>() / kMiB);
  if (!l["free_bytes"].is_null())
    s += fmt::format(", {:.0f} MiB free{}", l["free_bytes"].get<double>() / kMiB,
                     l.value("host_memory", false) ? " (host memory: a software renderer)" : "");
  else s += ", free memory not reported by the driver";
  s += "\n";
  for (const auto& e : j["scans"])
    s += fmt::format("  scan {:3} {:<24} {:8.1f} MiB  (textures {:.1f}, {} triangles {:.1f})\n", e["index"].get<int>(),
                     e["name"].get<std::string>(), e["bytes"].get<double>() / kMiB,
                     e["textures"].get<double>() / kMiB, e["triangle_count"].get<size_t>(),
                     e["triangles"].get<double>() / kMiB);
  s += fmt::format("total {:.1f} MiB for {}\n", j["total_bytes"].get<double>() / kMiB, counted(j["scans"].size(), "scan"));
  const auto& f = j["frame"];
  const size_t n = j["scans"].size();
  const int drawn = f["scans_drawn"].get<int>();
  const std::string which = drawn == static_cast<int>(n) ? (n == 1 ? "the scan" : fmt::format("all {} scans", n))
                                                         : fmt::format("the {} of {} scans the view draws", drawn, n);
  const int fit = f["layers_fit"].get<int>();
  const double per_layer_mib = f["layer_bytes_per_scan"].get<double>() / kMiB;
  const bool one_fits = f.value("one_layer_fits", true);
  const nlohmann::json over_what = f.value("one_layer_over", nlohmann::json());
  const bool over_budget = over_what == "layer_budget", over_texture = over_what == "texture_size";
  // The free memory the layers count is what is left once the targets are allocated.
  const std::string less_targets =
      f.contains("free_bytes_after_targets") && !f["free_bytes_after_targets"].is_null()
          ? fmt::format(" less the targets' {:.1f} MiB", f["target_bytes"].get<double>() / kMiB)
          : std::string();
  const std::string within =
      one_fits       ? fmt::format("{} within --layer-budget {:g} MiB", fit, f["layer_budget_mib"].get<double>())
      : over_budget  ? fmt::format("not even one within --layer-budget {:g} MiB", f["layer_budget_mib"].get<double>())
      : over_texture ? std::string("not even one within a 2 GiB texture (llvmpipe creates none larger)")
                     : fmt::format("not even one within three quarters of the {:.0f} MiB free{}",
                                   f["free_bytes"].get<double>() / kMiB, less_targets);
  const std::string over = over_budget    ? "over the budget"
                           : over_texture ? "over 2 GiB"
                                          : "beyond that share of the free memory";
  s += fmt::format("frame {} at {}x{}, {}: targets {:.1f} MiB; best / blend: {:.1f} MiB of layers per drawn "
                   "scan, {}: ",
                   f["view"].get<std::string>(), f["width"].get<int>(), f["height"].get<int>(),
                   counted(f["samples"].get<size_t>(), "sample"), f["target_bytes"].get<double>() / kMiB, per_layer_mib,
                   within);
  // Not even one layer fits: the renderer still takes one (FrameTargets::layers_that_fit is at
  // least 1). A lone drawn scan goes into it in one geometry pass (passes, auto); more are drawn
  // in batches of one by passes, while auto picks projective or those batches by its cost model.
  if (drawn == 0) s += "the view draws no scan\n";
  else if (!one_fits && drawn == 1)
    s += fmt::format("passes and auto still draw the scan into one layer, {}, in one geometry pass\n", over);
  else if (!one_fits)
    s += fmt::format("passes still draws {} in batches of one, the one layer {} (a front pass, then a geometry pass per "
                     "scan); auto chooses those batches or projective by its cost model\n",
                     which, over);
  else if (f["one_geometry_pass"].get<bool>())
    s += fmt::format("{} in one geometry pass ({:.1f} MiB)\n", which, double(drawn) * per_layer_mib);
  else
    s += fmt::format("{} in batches of {} (a front pass, then a geometry pass per batch; auto may choose projective)\n",
                     which, fit);
  if (f.contains("targets_fit_free") && f["targets_fit_free"] == false)
    s += fmt::format("the frame's targets alone ({:.1f} MiB) exceed the {:.1f} MiB free: render and "
                     "bench refuse this frame (lower --width/--height or --samples)\n",
                     f["target_bytes"].get<double>() / kMiB, f["free_bytes"].get<double>() / kMiB);
  if (!f.value("targets_texture_fits", true))
    s += fmt::format("this GPU creates no {}x{} RGBA32F target (llvmpipe none over 2 GiB): render and bench refuse this "
                     "frame (lower --width/--height or --samples)\n",
                     f["width"].get<int>() * samples_per_axis(f["samples"].get<int>()),
                     f["height"].get<int>() * samples_per_axis(f["samples"].get<int>()));
  return s;
}

}  // namespace texel::render
