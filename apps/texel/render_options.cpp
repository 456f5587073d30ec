#include "render_options.h"

#include <algorithm>
#include <charconv>
#include <sstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands.h"
#include "texel/core/error.h"

namespace texel::app {

namespace {

const char* onoff(bool b) { return b ? "on" : "off"; }

}  // namespace

std::shared_ptr<RenderArgs> add_render_options(CLI::App& app, const RenderArgsSpec& spec) {
  auto a = std::make_shared<RenderArgs>();
  render::RenderOptions& o = a->opts;
  o.mode = spec.default_mode;
  a->mode = render::to_string(o.mode);
  a->compositor = render::to_string(o.compositor);
  a->term = render::to_string(o.reliability_term);
  a->background = fmt::format("{},{},{}", o.background.x(), o.background.y(), o.background.z());
  a->lod = onoff(o.lod);
  const ReliabilityParams& r = o.reliability;
  if (spec.with_mode)
    app.add_option("--mode", a->mode, "default | scan-id | reliability | best | blend | xray (all fragments, on the lists)")
        ->capture_default_str();
  app.add_option("--compositor", a->compositor, "auto (the faster of projective and passes for the frame) | projective (one geometry pass) | passes | lists (per-pixel sorted fragment lists)")
      ->capture_default_str();
  app.add_option("--samples", o.samples, "Anti-aliasing samples per pixel: 1, 4, 9 or 16 (supersampling)")
      ->capture_default_str();
  app.add_option("--background", a->background, "Background colour R,G,B (sRGB, 0..1 or 0..255); alpha is 0 there")
      ->capture_default_str();
  app.add_option("--exclude-scan", o.exclude_scans, "Leave scan K out (0-based; repeatable)")->check(non_negative());
  app.add_option("--alpha", o.reliability.alpha, "Exponent of normal accuracy a_n (0 = off)")->default_val(r.alpha);
  app.add_option("--beta", o.reliability.beta, "Exponent of point-of-view confidence a_p (0 = off)")->default_val(r.beta);
  app.add_option("--gamma", o.reliability.gamma, "Exponent of range confidence a_r (0 = off)")->default_val(r.gamma);
  app.add_option("--delta", o.reliability.delta, "Exponent of triangle reliability a_t (0 = off)")->default_val(r.delta);
  app.add_option("--k-tau", o.reliability.k_tau, "Range compliance: multiple of the range noise")->default_val(r.k_tau);
  app.add_option("--c-tau", o.reliability.c_tau, "Range compliance: multiple of the eye pixel footprint")
      ->default_val(r.c_tau);
  app.add_option("--reliability-term", a->term, "What --mode reliability shows: w | normal | pov | range | triangle")
      ->capture_default_str();
  app.add_option("--lod", a->lod, "Screen-adaptive level of detail: on | off (full resolution)")->capture_default_str();
  app.add_option("--lod-pixels", o.lod_pixels, "LOD: coarsest level whose cells stay under this many output pixels")
      ->capture_default_str();
  app.add_option("--max-scans", o.max_scans, "Keep the K most reliable scans per view (0 = all)")->capture_default_str();
  app.add_option("--xray-opacity", o.xray_opacity, "xray: opacity of each fragment, front to back")->capture_default_str();
  app.add_flag("--xray-complexity", o.xray_complexity, "xray: show fragments per pixel in false colour");
  app.add_option("--list-budget", o.list_budget_mib, "lists / xray: node memory limit, MiB")->capture_default_str();
  app.add_option("--layer-budget", o.layer_budget_mib,
                 "passes: per-scan layer memory limit, MiB (all scans within it: one geometry pass)")
      ->capture_default_str();
  return a;
}

Eigen::Vector3f parse_background(const std::string& s) {
  std::vector<float> v;
  // Plain decimal numbers only, with nothing after the third: "0x10", " 1" and "0,0,0," are slips.
  size_t start = 0;
  while (true) {
    const size_t comma = s.find(',', start);
    const std::string part = s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    float x = 0;
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), x);
    if (part.empty() || ec != std::errc() || end != part.data() + part.size() || !std::isfinite(x) ||
        part.find_first_of("xXpP") != std::string::npos)
      throw Error(fmt::format("--background: '{}' is not R,G,B numbers", s));
    v.push_back(x);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (v.size() != 3) throw Error(fmt::format("--background: '{}' needs three components R,G,B", s));
  // One scale for all three: 0..1, or whole numbers 0..255 once any component is above 1 (so
  // 1.5 or 0.5,128,0 are refused rather than guessed).
  const bool bytes = v[0] > 1 || v[1] > 1 || v[2] > 1;
  if (bytes)
    for (float x : v)
      if (x != std::floor(x))
        throw Error(fmt::format("--background: '{}' mixes scales: give 0..1 values, or whole numbers 0..255", s));
  Eigen::Vector3f c(v[0], v[1], v[2]);
  if (bytes) c /= 255.0f;
  if (!(c.minCoeff() >= 0 && c.maxCoeff() <= 1))
    throw Error(fmt::format("--background: '{}' is outside 0..1 (or 0..255)", s));
  // 1,1,2: the 2 makes it bytes, so the 1s are 1/255, not full: say so rather than guess.
  if (bytes && (v[0] == 1 || v[1] == 1 || v[2] == 1))
    spdlog::warn("--background {}: read as whole numbers 0..255 (a component is above 1), so 1 is 1/255 there", s);
  return c;
}

std::vector<render::Mode> parse_mode_list(const std::string& s) {
  std::vector<render::Mode> modes;
  size_t start = 0;
  while (true) {
    const size_t comma = s.find(',', start);
    const std::string item = s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto m = render::parse_mode(item);
    if (!m)
      throw Error(item.empty() ? fmt::format("--modes '{}': an empty mode name", s)
                               : fmt::format("--modes: unknown mode '{}' ({})", item, kModeNames));
    if (std::find(modes.begin(), modes.end(), *m) != modes.end())
      throw Error(fmt::format("--modes: '{}' is listed twice", item));
    modes.push_back(*m);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return modes;
}

render::RenderOptions render_options(const RenderArgs& a) {
  render::RenderOptions o = a.opts;
  if (auto m = render::parse_mode(a.mode)) o.mode = *m;
  else throw Error(fmt::format("--mode: unknown mode '{}' ({})", a.mode, kModeNames));
  if (auto c = render::parse_compositor(a.compositor)) o.compositor = *c;
  else throw Error(fmt::format("--compositor: unknown compositor '{}' (auto, projective, passes, lists)", a.compositor));
  if (auto t = render::parse_reliability_term(a.term)) o.reliability_term = *t;
  else throw Error(fmt::format("--reliability-term: unknown term '{}' (w, normal, pov, range, triangle)", a.term));
  if (a.lod == "on") o.lod = true;
  else if (a.lod == "off") o.lod = false;
  else throw Error(fmt::format("--lod: expected on or off, got '{}'", a.lod));
  o.background = parse_background(a.background);
  render::check_options(o);
  return o;
}

void warn_unused_options(const render::RenderOptions& o, const std::vector<render::Mode>& modes) {
  using render::Mode;
  const render::RenderOptions d;
  const auto any = [&](std::initializer_list<Mode> of) {
    return std::any_of(modes.begin(), modes.end(), [&](Mode m) { return std::find(of.begin(), of.end(), m) != of.end(); });
  };
  std::string names;
  for (Mode m : modes) names += (names.empty() ? "" : ", ") + std::string(render::to_string(m));
  const std::string these = modes.size() == 1 ? "this is " + names : "the modes are " + names;
  if (o.compositor != d.compositor && !any({Mode::Best, Mode::Blend}))
    spdlog::warn("--compositor applies to --mode best and blend; {}",
                 modes.size() != 1 ? these
                 : modes[0] == Mode::Xray ? std::string("xray always composites fragment lists")
                                          : names + " has no compositor");
  if (o.reliability_term != d.reliability_term && !any({Mode::Reliability}))
    spdlog::warn("--reliability-term applies to --mode reliability only; {}", these);
  if (o.xray_complexity && !any({Mode::Xray})) spdlog::warn("--xray-complexity applies to --mode xray only; {}", these);
  if (o.xray_opacity != d.xray_opacity && !any({Mode::Xray})) spdlog::warn("--xray-opacity applies to --mode xray only; {}", these);
  const ReliabilityParams& p = o.reliability;
  const ReliabilityParams& q = d.reliability;
  if ((p.alpha != q.alpha || p.beta != q.beta || p.gamma != q.gamma || p.delta != q.delta || p.k_tau != q.k_tau ||
       p.c_tau != q.c_tau) &&
      !any({Mode::Best, Mode::Blend, Mode::Reliability}))
    spdlog::warn("the reliability options (--alpha, --beta, --gamma, --delta, --k-tau, --c-tau) apply to --mode best, blend "
                 "and reliability; {}", these);
  if (!o.lod && o.lod_pixels != d.lod_pixels) spdlog::warn("--lod-pixels applies with --lod on; this is --lod off");
  const bool lists = o.compositor == render::Compositor::Lists && any({Mode::Best, Mode::Blend});
  const bool passes = (o.compositor == render::Compositor::Passes || o.compositor == render::Compositor::Auto) &&
                      any({Mode::Best, Mode::Blend});
  if (o.layer_budget_mib != d.layer_budget_mib && !passes)
    spdlog::warn("--layer-budget applies to --mode best and blend with --compositor passes or auto; {}{}", these,
                 any({Mode::Best, Mode::Blend}) ? " with --compositor " + std::string(render::to_string(o.compositor)) : "");
  if (o.list_budget_mib != d.list_budget_mib && !lists && !any({Mode::Xray}))
    spdlog::warn("--list-budget applies to --compositor lists and --mode xray (fragment lists); {}{}", these,
                 any({Mode::Best, Mode::Blend}) ? " with --compositor " + std::string(render::to_string(o.compositor)) : "");
}

}  // namespace texel::app
