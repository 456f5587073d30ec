#include "texel/eval/evaluate.h"

#include <algorithm>
#include <set>
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>

#include "texel/io/json_write.h"
#include "texel/core/plural.h"
#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/eval/metrics.h"
#include "texel/eval/report_images.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"

namespace texel::eval {
namespace fs = std::filesystem;
using render::Mode;

namespace {

// The terms --ablate switches off, by the exponent that controls each.
struct Term {
  const char* name;
  double ReliabilityParams::*exponent;
};
constexpr Term kTerms[] = {{"alpha (normal accuracy)", &ReliabilityParams::alpha},
                           {"beta (point of view)", &ReliabilityParams::beta},
                           {"gamma (range)", &ReliabilityParams::gamma},
                           {"delta (triangle)", &ReliabilityParams::delta}};

struct Measured {
  double psnr, ssim, coverage;
};

Measured measure(const ImageU8& rendered, const GroundTruth& gt) {
  return {psnr(rendered, gt.rgb, &gt.mask), ssim(rendered, gt.rgb, &gt.mask), coverage(rendered, &gt.mask)};
}

// The rendered z against the true z (ViewMetrics::depth_*): the geometry the colour sits on.
void measure_depth(const ImageF& z, const GroundTruth& gt, ViewMetrics& vm) {
  if (gt.z.data.empty()) return;
  TEXEL_CHECK(z.w == gt.z.w && z.h == gt.z.h, "rendered depth size differs from the view");
  double abs_sum = 0, sq_sum = 0;
  size_t truth = 0, covered = 0, inliers = 0;
  for (size_t i = 0; i < gt.z.data.size(); ++i) {
    const double t = gt.z.data[i];
    if (!(t > 0) || !gt.mask.data[i]) continue;
    ++truth;
    const double r = z.data[i];
    if (!(r > 0)) continue;
    ++covered;
    const double e = std::abs(r - t);
    abs_sum += e;
    sq_sum += e * e;
    inliers += e <= 0.01 * t;
  }
  if (truth == 0) return;
  vm.depth_inliers = static_cast<double>(inliers) / static_cast<double>(truth);
  if (covered == 0) return;
  vm.depth_mae = abs_sum / static_cast<double>(covered);
  vm.depth_rmse = std::sqrt(sq_sum / static_cast<double>(covered));
}

double mean_of(const std::vector<double>& v) {
  double s = 0;
  size_t n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x, ++n;
  return n ? s / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

void check_options(const TexelModel& model, const EvalOptions& opts) {
  if (opts.modes.empty()) throw Error("--modes: give at least one mode");
  for (size_t i = 0; i < opts.modes.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (opts.modes[i] == opts.modes[j])
        throw Error(fmt::format("--modes: '{}' is listed twice", render::to_string(opts.modes[i])));
  for (Mode m : opts.modes) {
    render::RenderOptions ro = opts.render;
    ro.mode = m;
    render::check_options(ro);
  }
  render::check_exclusions(model, opts.render.exclude_scans);
}

}  // namespace

double mean_psnr(const std::vector<double>& v) {
  std::vector<double> capped;
  for (double x : v) capped.push_back(std::isinf(x) && x > 0 ? kPsnrCapDb : x);
  return mean_of(capped);
}

EvalReport evaluate(const TexelModel& model, const EvalOptions& opts, const fs::path& image_dir) {
  check_options(model, opts);
  EvalReport rep;
  rep.dataset = model.root.string();
  // Not value_or: default_protocol warns when it picks leave-one-out for an empty test file.
  rep.protocol = opts.protocol ? *opts.protocol : default_protocol(model);
  rep.options = opts;
  std::vector<EvalCase> cases = make_cases(model, rep.protocol, opts.every);
  // A held-out view whose model --exclude-scan empties has nothing to draw: left out, said once.
  {
    std::vector<std::string> empty;
    std::erase_if(cases, [&](const EvalCase& c) {
      std::set<int> out(opts.render.exclude_scans.begin(), opts.render.exclude_scans.end());
      out.insert(c.exclude.begin(), c.exclude.end());
      const bool none_left = out.size() >= model.scans.size();
      if (none_left) empty.push_back(c.name);
      return none_left;
    });
    if (!empty.empty())
      spdlog::warn("eval: {} left out: --exclude-scan and the held-out scan leave no scan to draw ({}{})",
                   counted(empty.size(), "view"), empty.front(), empty.size() > 1 ? ", ..." : "");
    if (cases.empty() && !empty.empty())
      fail(model.root, "eval: no view has a scan left to draw once --exclude-scan and the held-out scan are left out");
  }

  // Ablation runs best and blend (those asked for; both when neither is).
  std::vector<Mode> ablated;
  if (opts.ablate) {
    for (Mode m : opts.modes)
      if (m == Mode::Best || m == Mode::Blend) ablated.push_back(m);
    if (ablated.empty()) ablated = {Mode::Best, Mode::Blend};
  }
  auto in_modes = [&](Mode m) { return std::find(opts.modes.begin(), opts.modes.end(), m) != opts.modes.end(); };
  // A term whose exponent is already 0 has nothing to switch off: its row would repeat the
  // baseline, which is then labelled with the terms that are off as given.
  std::vector<size_t> terms;
  std::string given_off;
  for (size_t t = 0; t < std::size(kTerms); ++t) {
    if (opts.render.reliability.*kTerms[t].exponent != 0) {
      terms.push_back(t);
      continue;
    }
    const std::string name = kTerms[t].name;
    given_off += (given_off.empty() ? "" : ", ") + name.substr(0, name.find(' '));
  }
  if (!ablated.empty() && !given_off.empty())
    spdlog::warn("eval --ablate: {} {} 0 as given, so {} left out of the ablation", given_off,
                 terms.size() + 1 < std::size(kTerms) ? "are" : "is", terms.size() + 1 < std::size(kTerms) ? "their rows are" : "its row is");
  size_t renders_per_case = opts.modes.size();
  for (Mode m : ablated) renders_per_case += terms.size() + (in_modes(m) ? 0 : 1);

  gpu::tune_allocator_for_rendering();
  auto ctx = gpu::create_headless_context();
  rep.gl_renderer = ctx->info().renderer;
  rep.gl_version = ctx->info().version;
  render::Renderer renderer(*ctx, model);
  if (!image_dir.empty()) fs::create_directories(image_dir / "views");

  auto options_for = [&](Mode m, const EvalCase& c) {
    render::RenderOptions ro = opts.render;
    ro.mode = m;
    for (int k : c.exclude)
      if (std::find(ro.exclude_scans.begin(), ro.exclude_scans.end(), k) == ro.exclude_scans.end())
        ro.exclude_scans.push_back(k);
    return ro;
  };
  auto render_checked = [&](const EvalCase& c, const render::RenderOptions& ro, const GroundTruth& gt) {
    render::RenderResult r = renderer.render(c.view, ro);
    TEXEL_CHECK(r.rgba.w == gt.rgb.w && r.rgba.h == gt.rgb.h && r.rgba.c == 4, "render size differs from the view");
    return r;
  };

  // The first frame of each mode compiles shaders and allocates targets: render it once so
  // render_ms measures steady frames.
  // The first view's ground truth is kept for its turn (loaded once: its warnings said once).
  std::optional<GroundTruth> first_gt;
  if (!cases.empty()) {
    first_gt = load_ground_truth(model, rep.protocol, cases[0]);
    for (Mode m : opts.modes) render_checked(cases[0], options_for(m, cases[0]), *first_gt);
  }

  // Per-mode accumulators for the ablation: key (mode, term index; -1 = all terms on).
  std::map<std::pair<int, int>, std::vector<Measured>> abl;
  Progress progress("eval", cases.size() * renders_per_case);
  for (const EvalCase& c : cases) {
    const GroundTruth gt = first_gt ? std::move(*first_gt) : load_ground_truth(model, rep.protocol, c);
    first_gt.reset();
    if (mask_count(&gt.mask, gt.mask.w, gt.mask.h) == 0)
      spdlog::warn("eval: {} has an empty mask (no foreground / no valid depth): metrics are null", c.name);
    const std::string slug = case_slug(c.name);
    std::vector<std::pair<std::string, ImageU8>> panels{{"ground truth", gt.rgb}};
    for (Mode m : opts.modes) {
      const render::RenderResult r = render_checked(c, options_for(m, c), gt);
      const Measured me = measure(r.rgba, gt);
      ViewMetrics vm{c.name, render::to_string(m), me.psnr, me.ssim, me.coverage, r.gpu_ms, "", c.gt_path};
      measure_depth(r.depth, gt, vm);
      abl[{int(m), -1}].push_back(me);
      if (!image_dir.empty()) {
        const ImageU8 rgb = composite_on_black(r.rgba);
        vm.image = fmt::format("views/{}_{}.png", slug, render::to_string(m));
        save_png(image_dir / vm.image, r.rgba);
        save_png(image_dir / fmt::format("views/{}_{}_error.png", slug, render::to_string(m)),
                 error_heatmap(rgb, gt.rgb, gt.mask));
        panels.emplace_back(fmt::format("{}  {}", render::to_string(m), format_measure(me.psnr, 2, "dB")), rgb);
      }
      rep.views.push_back(std::move(vm));
      progress.step();
    }
    if (!image_dir.empty()) save_png(image_dir / fmt::format("views/{}_compare.png", slug), side_by_side(panels));

    for (Mode m : ablated) {
      if (!in_modes(m)) {
        abl[{int(m), -1}].push_back(measure(render_checked(c, options_for(m, c), gt).rgba, gt));
        progress.step();
      }
      for (size_t t : terms) {
        render::RenderOptions ro = options_for(m, c);
        ro.reliability.*kTerms[t].exponent = 0;
        abl[{int(m), int(t)}].push_back(measure(render_checked(c, ro, gt).rgba, gt));
        progress.step();
      }
    }
  }

  auto means = [](const std::vector<Measured>& v, double& p, double& s, double& cov) {
    std::vector<double> ps, ss, cs;
    for (const Measured& m : v) ps.push_back(m.psnr), ss.push_back(m.ssim), cs.push_back(m.coverage);
    p = mean_psnr(ps);
    s = mean_of(ss);
    cov = mean_of(cs);
  };
  for (Mode m : opts.modes) {
    ModeSummary s;
    s.mode = render::to_string(m);
    std::vector<double> ms;
    for (const ViewMetrics& v : rep.views)
      if (v.mode == s.mode && !std::isnan(v.psnr)) ms.push_back(v.render_ms), ++s.views;
    means(abl[{int(m), -1}], s.psnr, s.ssim, s.coverage);
    s.render_ms = mean_of(ms);
    std::vector<double> mae, rmse, inl;
    for (const ViewMetrics& v : rep.views)
      if (v.mode == s.mode && !std::isnan(v.depth_inliers)) {
        inl.push_back(v.depth_inliers);
        if (!std::isnan(v.depth_mae)) mae.push_back(v.depth_mae), rmse.push_back(v.depth_rmse);
      }
    s.depth_views = inl.size();
    if (!inl.empty()) s.depth_inliers = mean_of(inl);
    if (!mae.empty()) s.depth_mae = mean_of(mae), s.depth_rmse = mean_of(rmse);
    rep.summary.push_back(s);
  }
  for (Mode m : ablated) {
    AblationRow full;
    means(abl[{int(m), -1}], full.psnr, full.ssim, full.coverage);
    full.mode = render::to_string(m);
    full.term = given_off.empty() ? "none (all terms on)" : "none (" + given_off + " off as given)";
    rep.ablation.push_back(full);
    for (size_t t : terms) {
      AblationRow row;
      row.mode = full.mode;
      row.term = std::string(kTerms[t].name) + " off";
      means(abl[{int(m), int(t)}], row.psnr, row.ssim, row.coverage);
      row.delta_psnr = row.psnr - full.psnr;
      rep.ablation.push_back(row);
    }
  }
  // Every view's mask empty: nothing was measured, and a report of null means would say nothing.
  if (!cases.empty() && std::all_of(rep.summary.begin(), rep.summary.end(), [](const ModeSummary& s) { return s.views == 0; }))
    failf(model.root, "eval: none of the {} views could be measured: each one's ground-truth mask is empty (no "
          "foreground / no valid depth)", cases.size());
  for (const ModeSummary& s : rep.summary)
    spdlog::info("eval: {:<8} PSNR {}  SSIM {}  coverage {}  {} ms/frame ({})", s.mode, format_measure(s.psnr, 2, "dB"),
                 format_measure(s.ssim, 4), format_measure(s.coverage, 4), format_measure(s.render_ms, 1),
                 counted(s.views, "view"));
  return rep;
}

EvalReport evaluate_to_dir(const TexelModel& model, const EvalOptions& opts, const fs::path& out,
                           const std::function<void(const EvalReport&)>& before_commit) {
  check_output_folder_not_input(model, out);  // its images would go with the old report
  AtomicDir dir(out);
  EvalReport rep = evaluate(model, opts, opts.images ? dir.path() : fs::path());
  write_file_atomic(dir.path() / "report.json", report_json_text(report_json(rep)) + "\n");
  write_file_atomic(dir.path() / "report.md", report_markdown(rep));
  if (before_commit) before_commit(rep);
  dir.commit();
  return rep;
}

}  // namespace texel::eval
