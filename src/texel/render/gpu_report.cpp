#include "texel/render/gpu_report.h"

#include <fmt/format.h>

#include "texel/gpu/context.h"
#include "texel/gpu/limits.h"
#include "texel/render/gpu_scans.h"

namespace texel::render {

nlohmann::json describe_gpu(const TexelModel& model) {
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
  return s;
}

}  // namespace texel::render
