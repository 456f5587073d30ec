#pragma once
// `texel eval` (DESIGN.md §8, issue 5): renders a model at held-out views in several modes,
// measures PSNR / SSIM / coverage / render time against the ground truth, optionally ablates
// each reliability term, and writes a report folder.
#include <cmath>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "texel/eval/protocol.h"
#include "texel/render/renderer.h"

namespace texel::eval {

struct EvalOptions {
  std::vector<render::Mode> modes{render::Mode::Default, render::Mode::Best, render::Mode::Blend};
  std::optional<Protocol> protocol;  // nullopt: default_protocol(model)
  int every = 1;                     // evaluate every N-th view / scan
  render::RenderOptions render;      // applied to every mode (its mode field is replaced)
  bool ablate = false;               // re-run best/blend with each reliability term off in turn
  bool images = true;                // write rendered, side-by-side and error-map PNGs
};

// Infinite PSNR (a render identical to the ground truth over the mask) is written as JSON null
// per view and counted as this many dB in means, so a mean stays a finite number.
constexpr double kPsnrCapDb = 100.0;

struct ViewMetrics {
  std::string view, mode;
  double psnr = 0, ssim = 0, coverage = 0;  // NaN when the mask is empty
  double render_ms = 0;                      // Renderer's glFinish-fenced frame time
  std::string image;                         // rendered PNG, relative to the report folder ("" if none)
  std::filesystem::path gt;                  // ground-truth image, absolute
  // Against the view's ground-truth depth (NaN without one, or with no pixel to compare): over
  // masked pixels with a true depth, the mean absolute and RMS z error (metres) where the render
  // covers them, and the fraction of them the render covers within 1 % of the true z.
  double depth_mae = std::nan(""), depth_rmse = std::nan(""), depth_inliers = std::nan("");
};

struct ModeSummary {
  std::string mode;
  double psnr = 0, ssim = 0, coverage = 0, render_ms = 0;  // means over views with a non-empty mask
  size_t views = 0;
  // Means over the views with ground-truth depth (ViewMetrics); NaN when none has it.
  double depth_mae = std::nan(""), depth_rmse = std::nan(""), depth_inliers = std::nan("");
  size_t depth_views = 0;
};

// One reliability term switched off (exponent 0) for one mode, against the full weighting.
struct AblationRow {
  std::string mode, term;  // term: "alpha (normal)", ...
  double psnr = 0, ssim = 0, coverage = 0;
  double delta_psnr = 0;   // psnr - psnr with every term on (negative: the term helps)
};

struct EvalReport {
  std::string dataset;
  Protocol protocol = Protocol::TestViews;
  EvalOptions options;
  std::vector<ViewMetrics> views;
  std::vector<ModeSummary> summary;  // in the order of options.modes
  std::vector<AblationRow> ablation;
  std::string gl_renderer, gl_version;
};

// Renders and measures every case in every mode on a headless GL context. When `image_dir` is
// not empty, the rendered PNGs, a labelled side-by-side (ground truth | each mode) and an error
// heat-map per mode are written there under views/.
EvalReport evaluate(const TexelModel& model, const EvalOptions& opts, const std::filesystem::path& image_dir);

// evaluate() into `out` (written atomically: the folder appears complete or not at all), with
// report.json and report.md.
// `before_commit` (may be empty) runs on the finished report before the folder is put in place:
// a throw there leaves no folder.
EvalReport evaluate_to_dir(const TexelModel& model, const EvalOptions& opts, const std::filesystem::path& out,
                           const std::function<void(const EvalReport&)>& before_commit = {});

// A mean over finite-or-infinite values: infinity counted as kPsnrCapDb, NaN skipped.
double mean_psnr(const std::vector<double>& v);

// A measure as text, for the console and report.md: "n/a" where there was nothing to measure
// (NaN: an empty mask, no covered pixel with a true depth; report.json's null), "inf" for an
// infinite PSNR (identical images), else `digits` decimals followed by " " + `unit` when given.
std::string format_measure(double v, int digits, const std::string& unit = "");

// One mode's summary as `texel eval` prints it on the console (no newline).
std::string summary_line(const ModeSummary& s);

nlohmann::json report_json(const EvalReport& r);
std::string report_markdown(const EvalReport& r);
nlohmann::json render_options_json(const render::RenderOptions& o);

}  // namespace texel::eval
