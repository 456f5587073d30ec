// report.json and report.md of `texel eval`.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "texel/core/plural.h"
#include "texel/eval/evaluate.h"

namespace texel::eval {
namespace {
using nlohmann::json;

// JSON has no infinity or NaN: both become null (see kPsnrCapDb for means).
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string fmt_psnr(double v) { return format_measure(v, 2); }
std::string fmt_num(double v, int digits) { return std::isfinite(v) ? format_measure(v, digits) : "n/a"; }

const char* kSsimDefinition =
    "SSIM (Wang et al. 2004): 11x11 Gaussian window, sigma 1.5, K1 = 0.01, K2 = 0.03, L = 255, population "
    "covariances, on each RGB channel and averaged over the channels, then averaged over the mask; the window is "
    "truncated and renormalised at the image border.";
const char* kPsnrDefinition =
    "PSNR: 8-bit RGB, peak 255, MSE over the mask and the three channels. Both images are composited on black by "
    "their own straight alpha (rounded to 8 bits) first, so render holes count as errors.";
const char* kDepthDefinition =
    "for test views with a depth file (z along the view axis; a range file is converted along the pinhole ray), over "
    "masked pixels with a true depth: the mean absolute and RMS error of the rendered z (that of the surface the mode "
    "shows: best's winner, blend's weighted mean, the front otherwise) where the render covers them (depth_mae_m, "
    "depth_rmse_m, metres), and the fraction of them rendered within 1 % of the true z "
    "(depth_inliers, holes count as misses).";

}  // namespace

std::string format_measure(double v, int digits, const std::string& unit) {
  if (std::isnan(v)) return "n/a";
  const std::string n = std::isinf(v) ? (v > 0 ? "inf" : "-inf") : fmt::format("{:.{}f}", v, digits);
  return unit.empty() ? n : n + " " + unit;
}

std::string summary_line(const ModeSummary& s) {
  std::string line = fmt::format("{:<8} PSNR {:>9}  SSIM {}  coverage {}  ({})", s.mode, format_measure(s.psnr, 2, "dB"),
                                 format_measure(s.ssim, 4), format_measure(s.coverage, 4), counted(s.views, "view"));
  // The error is over the pixels the render covers: none covered leaves it n/a (and the fraction
  // within 1 % at 0).
  if (s.depth_views)
    line += fmt::format("  depth error {}, {} within 1 %", format_measure(1e3 * s.depth_mae, 2, "mm"),
                        format_measure(s.depth_inliers, 4));
  return line;
}

json render_options_json(const render::RenderOptions& o) {
  const ReliabilityParams& p = o.reliability;
  return json{{"compositor", render::to_string(o.compositor)},
              {"samples", o.samples},
              {"background", {o.background.x(), o.background.y(), o.background.z()}},
              {"exclude_scans", o.exclude_scans},
              {"alpha", p.alpha},
              {"beta", p.beta},
              {"gamma", p.gamma},
              {"delta", p.delta},
              {"k_tau", p.k_tau},
              {"c_tau", p.c_tau},
              {"lod", o.lod},
              {"max_scans", o.max_scans}};
}

json report_json(const EvalReport& r) {
  json views = json::array();
  for (const ViewMetrics& v : r.views)
    views.push_back({{"view", v.view},
                     {"mode", v.mode},
                     {"psnr", num(v.psnr)},
                     {"psnr_infinite", std::isinf(v.psnr)},
                     {"ssim", num(v.ssim)},
                     {"coverage", num(v.coverage)},
                     {"render_ms", num(v.render_ms)},
                     {"image", v.image},
                     {"gt", v.gt.string()},
                     {"depth_mae_m", num(v.depth_mae)},
                     {"depth_rmse_m", num(v.depth_rmse)},
                     {"depth_inliers", num(v.depth_inliers)}});
  json summary = json::object();
  for (const ModeSummary& s : r.summary)
    summary[s.mode] = {{"psnr", num(s.psnr)},
                       {"ssim", num(s.ssim)},
                       {"coverage", num(s.coverage)},
                       {"render_ms", num(s.render_ms)},
                       {"views", s.views},
                       {"depth_mae_m", num(s.depth_mae)},
                       {"depth_rmse_m", num(s.depth_rmse)},
                       {"depth_inliers", num(s.depth_inliers)},
                       {"depth_views", s.depth_views}};
  json ablation = json::array();
  for (const AblationRow& a : r.ablation)
    ablation.push_back({{"mode", a.mode},
                        {"term", a.term},
                        {"psnr", num(a.psnr)},
                        {"ssim", num(a.ssim)},
                        {"coverage", num(a.coverage)},
                        {"delta_psnr", num(a.delta_psnr)}});
  json modes = json::array();
  for (render::Mode m : r.options.modes) modes.push_back(render::to_string(m));
  return json{{"texel_version", TEXEL_VERSION},
              {"gl_renderer", r.gl_renderer},
              {"gl_version", r.gl_version},
              {"dataset", r.dataset},
              {"protocol", to_string(r.protocol)},
              {"options",
               {{"modes", modes},
                {"every", r.options.every},
                {"ablate", r.options.ablate},
                {"render", render_options_json(r.options.render)}}},
              {"metrics",
               {{"psnr", kPsnrDefinition},
                {"ssim", kSsimDefinition},
                {"coverage", "fraction of the mask where the render has alpha > 127"},
                {"render_ms", "the renderer's glFinish-fenced frame time"},
                {"depth", kDepthDefinition},
                {"infinite_psnr", fmt::format("an identical render has psnr null and psnr_infinite true; means count "
                                              "it as {} dB; null metrics elsewhere mean an empty mask",
                                              kPsnrCapDb)}}},
              {"views", views},
              {"summary", summary},
              {"ablation", ablation}};
}

std::string report_markdown(const EvalReport& r) {
  std::string md = fmt::format("# texel eval: {}\n\n", r.dataset);
  md += fmt::format("Protocol `{}`, texel {}, GL renderer `{}`.\n\n", to_string(r.protocol), TEXEL_VERSION,
                    r.gl_renderer);
  const render::RenderOptions& o = r.options.render;
  const ReliabilityParams& p = o.reliability;
  md += fmt::format(
      "Options: compositor {}, samples {}, alpha {}, beta {}, gamma {}, delta {}, k_tau {}, c_tau {}, every {}.\n\n",
      render::to_string(o.compositor), o.samples, p.alpha, p.beta, p.gamma, p.delta, p.k_tau, p.c_tau,
      r.options.every);
  md += "## Summary (means over views)\n\n| mode | PSNR (dB) | SSIM | coverage | ms/frame | views |\n"
        "|---|---:|---:|---:|---:|---:|\n";
  for (const ModeSummary& s : r.summary)
    md += fmt::format("| {} | {} | {} | {} | {} | {} |\n", s.mode, fmt_psnr(s.psnr), fmt_num(s.ssim, 4),
                      fmt_num(s.coverage, 4), fmt_num(s.render_ms, 1), s.views);
  if (!r.ablation.empty()) {
    md += "\n## Ablation (each reliability term off in turn: exponent 0)\n\n"
          "| mode | term | PSNR (dB) | change (dB) | SSIM | coverage |\n|---|---|---:|---:|---:|---:|\n";
    for (const AblationRow& a : r.ablation)
      md += fmt::format("| {} | {} | {} | {} | {} | {} |\n", a.mode, a.term, fmt_psnr(a.psnr),
                        a.term.starts_with("none")        ? std::string("")
                        : std::isfinite(a.delta_psnr) ? fmt::format("{:+.2f}", a.delta_psnr)
                                                      : format_measure(a.delta_psnr, 2),
                        fmt_num(a.ssim, 4), fmt_num(a.coverage, 4));
    md += "\nA negative change means the term earns its place: switching it off costs PSNR.\n";
  }
  if (std::any_of(r.summary.begin(), r.summary.end(), [](const ModeSummary& s) { return s.depth_views > 0; })) {
    md += "\n## Depth against the ground truth (means over views with a depth file)\n\n"
          "| mode | mean abs error (mm) | RMS error (mm) | within 1 % | views |\n|---|---:|---:|---:|---:|\n";
    for (const ModeSummary& s : r.summary)
      md += fmt::format("| {} | {} | {} | {} | {} |\n", s.mode, fmt_num(1e3 * s.depth_mae, 2), fmt_num(1e3 * s.depth_rmse, 2),
                        fmt_num(s.depth_inliers, 4), s.depth_views);
  }
  md += "\n## Views\n\n| view | mode | PSNR (dB) | SSIM | coverage | ms | image |\n|---|---|---:|---:|---:|---:|---|\n";
  for (const ViewMetrics& v : r.views)
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", v.view, v.mode, fmt_psnr(v.psnr), fmt_num(v.ssim, 4),
                      fmt_num(v.coverage, 4), fmt_num(v.render_ms, 1), v.image.empty() ? "" : "`" + v.image + "`");
  md += fmt::format("\n## Metrics\n\n- {}\n- {}\n- Coverage: the fraction of the mask the render covers "
                    "(alpha > 127).\n- An infinite PSNR (identical images) counts as {} dB in means.\n- Depth: {}\n",
                    kPsnrDefinition, kSsimDefinition, kPsnrCapDb, kDepthDefinition);
  return md;
}

}  // namespace texel::eval
