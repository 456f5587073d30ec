#include "texel/eval/bench.h"

#include <algorithm>
#include <chrono>

#include <epoxy/gl.h>
#include <fmt/format.h>

#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/gpu/context.h"
#include "texel/io/dataset.h"
#include "texel/model/tessellate.h"
#include "texel/render/view_select.h"

namespace texel::eval {
namespace {
using nlohmann::json;
using render::Compositor;
using render::Mode;

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

bool uses_compositor(Mode m) { return m == Mode::Best || m == Mode::Blend; }

}  // namespace

void BenchOptions::Check() const {
  if (frames < 1) throw Error(fmt::format("--frames must be >= 1, got {}", frames));
  if (warmup < 0) throw Error(fmt::format("--warmup must be >= 0, got {}", warmup));
  if (width < 0 || height < 0) throw Error(fmt::format("--width/--height must be >= 0, got {}x{}", width, height));
  if (modes.empty()) throw Error("--modes: give at least one mode");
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
  j["load_ms"] = ms_since(t0);
  j["scans"] = model.scans.size();

  // The CPU reference tessellation (normals, triangles, discontinuity test) of every scan; the
  // GPU builds vertices from the range texture, so this is the cost of the CPU paths (export).
  t0 = std::chrono::steady_clock::now();
  size_t triangles = 0;
  for (const TexelImage& s : model.scans) triangles += tessellate(s).indices.size() / 3;
  j["tessellate_ms"] = ms_since(t0);
  j["triangles"] = triangles;

  const std::string spec = !opts.view.empty() ? opts.view : model.test_views.empty() ? "scan:0" : "test:0";
  const CameraView view = render::resize_view(render::select_view(model, spec), opts.width, opts.height);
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
    json comps = json::object();
    double best_ms = 0;
    std::string best_name;
    const std::vector<Compositor> tried =
        uses_compositor(m) ? std::vector<Compositor>{Compositor::Projective, Compositor::Passes, Compositor::Lists}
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
      for (int i = 0; i < opts.warmup; ++i) renderer.render(view, ro);
      std::vector<double> t;
      for (int i = 0; i < opts.frames; ++i) t.push_back(renderer.render(view, ro).gpu_ms);
      const double med = median(t);
      const std::string name = uses_compositor(m) ? render::to_string(c) : "none";
      comps[name] = med;
      if (best_name.empty() || med < best_ms) best_ms = med, best_name = name;
      spdlog::info("bench: {} / {}: {:.2f} ms (median of {})", render::to_string(m), name, med, opts.frames);
    }
    progress.step(2);
    modes[render::to_string(m)] = {{"frame_ms", best_ms}, {"compositor", best_name}, {"compositors", comps}};
  }
  // Ratios to default from this run; default is measured even when not asked for.
  double default_ms = 0;
  if (modes.contains("default")) {
    default_ms = modes["default"]["frame_ms"].get<double>();
  } else {
    render::RenderOptions ro = opts.render;
    ro.mode = Mode::Default;
    for (int i = 0; i < opts.warmup; ++i) renderer.render(view, ro);
    std::vector<double> t;
    for (int i = 0; i < opts.frames; ++i) t.push_back(renderer.render(view, ro).gpu_ms);
    default_ms = median(t);
    j["default_frame_ms"] = default_ms;
  }
  for (auto& [name, m] : modes.items()) m["ratio_to_default"] = m["frame_ms"].get<double>() / default_ms;
  j["modes"] = modes;
  return j;
}

std::string format_bench(const json& j) {
  std::string s = fmt::format("{}: {} scans, {} on {}x{} ({})\n", j["dataset"].get<std::string>(),
                              j["scans"].get<size_t>(), j["view"].get<std::string>(), j["width"].get<int>(),
                              j["height"].get<int>(), j["gl_renderer"].get<std::string>());
  s += fmt::format("load {:.1f} ms, tessellate {:.1f} ms (CPU), upload {:.1f} ms, GPU memory {:.2f} MiB\n",
                   j["load_ms"].get<double>(), j["tessellate_ms"].get<double>(), j["upload_ms"].get<double>(),
                   j["gpu_bytes"]["total"].get<double>() / (1 << 20));
  for (const auto& [name, m] : j["modes"].items()) {
    std::string comps;
    for (const auto& [c, ms] : m["compositors"].items()) comps += fmt::format(" {} {:.2f}", c, ms.get<double>());
    s += fmt::format("{:<12} {:8.2f} ms  x{:.2f} default  ({} ms)\n", name, m["frame_ms"].get<double>(),
                     m["ratio_to_default"].get<double>(), comps.substr(1));
  }
  return s;
}

}  // namespace texel::eval
