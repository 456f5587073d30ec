#include "texel/render/gpu_report.h"

#include <algorithm>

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
  // (and three quarters of the memory free now); else batches.
  const int w = view.intrinsics.w, h = view.intrinsics.h, ss = samples_per_axis(frame.samples);
  const int fit = FrameTargets::layers_that_fit(w, h, ss, frame.layer_budget_mib);
  o.mode = Mode::Blend;
  const std::vector<ScanChoice> choice = select_scans(scans.bounds(), view, o, true);
  const auto drawn = static_cast<int>(std::count_if(choice.begin(), choice.end(), [](const ScanChoice& c) { return c.drawn; }));
  j["frame"] = {{"view", view.name},
                {"width", w},
                {"height", h},
                {"samples", frame.samples},
                {"target_bytes", FrameTargets::target_bytes(w, h, ss)},
                {"layer_bytes_per_scan", FrameTargets::bytes_per_layer(w, h, ss)},
                {"layer_budget_mib", frame.layer_budget_mib},
                {"layers_fit", fit},
                {"scans_drawn", drawn},
                {"one_geometry_pass", drawn > 0 && drawn <= fit}};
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
  s += fmt::format("total {:.1f} MiB for {} scans\n", j["total_bytes"].get<double>() / kMiB, j["scans"].size());
  const auto& f = j["frame"];
  const size_t n = j["scans"].size();
  const int drawn = f["scans_drawn"].get<int>();
  const std::string which = drawn == static_cast<int>(n) ? (n == 1 ? "the scan" : fmt::format("all {} scans", n))
                                                         : fmt::format("the {} of {} scans the view draws", drawn, n);
  const int fit = f["layers_fit"].get<int>();
  s += fmt::format("frame {} at {}x{}, {}: targets {:.1f} MiB; best / blend: {:.1f} MiB of layers per drawn "
                   "scan, {} within --layer-budget {:g} MiB: ",
                   f["view"].get<std::string>(), f["width"].get<int>(), f["height"].get<int>(),
                   counted(f["samples"].get<size_t>(), "sample"),
                   f["target_bytes"].get<double>() / kMiB, f["layer_bytes_per_scan"].get<double>() / kMiB, fit,
                   f["layer_budget_mib"].get<double>());
  s += f["one_geometry_pass"].get<bool>()
           ? fmt::format("{} in one geometry pass ({:.1f} MiB)\n", which,
                         double(drawn) * f["layer_bytes_per_scan"].get<double>() / kMiB)
       : drawn == 0 ? std::string("the view draws no scan\n")
                    : fmt::format("{} in batches of {} (a front pass, then a geometry pass per batch; auto may "
                                  "choose projective)\n", which, fit);
  return s;
}

}  // namespace texel::render
