// Names of modes, compositors and reliability terms on the command line, and option checks.
#include <cmath>
#include <utility>

#include "texel/core/error.h"
#include "texel/render/renderer.h"

namespace texel::render {

namespace {

constexpr std::pair<Mode, const char*> kModes[] = {
    {Mode::Default, "default"}, {Mode::ScanId, "scan-id"}, {Mode::Reliability, "reliability"},
    {Mode::Best, "best"},       {Mode::Blend, "blend"},    {Mode::Xray, "xray"}};
constexpr std::pair<Compositor, const char*> kCompositors[] = {
    {Compositor::Auto, "auto"}, {Compositor::Projective, "projective"}, {Compositor::Passes, "passes"},
    {Compositor::Lists, "lists"}};
constexpr std::pair<ReliabilityTerm, const char*> kTerms[] = {{ReliabilityTerm::W, "w"},
                                                              {ReliabilityTerm::Normal, "normal"},
                                                              {ReliabilityTerm::Pov, "pov"},
                                                              {ReliabilityTerm::Range, "range"},
                                                              {ReliabilityTerm::Triangle, "triangle"}};

template <typename E, size_t N>
const char* name_of(const std::pair<E, const char*> (&table)[N], E e) {
  for (const auto& [v, n] : table)
    if (v == e) return n;
  return "?";
}

template <typename E, size_t N>
std::optional<E> parse(const std::pair<E, const char*> (&table)[N], const std::string& s) {
  for (const auto& [v, n] : table)
    if (s == n) return v;
  return std::nullopt;
}

}  // namespace

const char* to_string(Mode m) { return name_of(kModes, m); }
const char* to_string(Compositor c) { return name_of(kCompositors, c); }
const char* to_string(ReliabilityTerm t) { return name_of(kTerms, t); }
std::optional<Mode> parse_mode(const std::string& s) { return parse(kModes, s); }
std::optional<Compositor> parse_compositor(const std::string& s) { return parse(kCompositors, s); }
std::optional<ReliabilityTerm> parse_reliability_term(const std::string& s) { return parse(kTerms, s); }

int samples_per_axis(int samples) { return static_cast<int>(std::lround(std::sqrt(samples))); }

void check_options(const RenderOptions& o) {
  if (o.max_scans < 0) throw Error(fmt::format("--max-scans must be >= 0, got {}", o.max_scans));
  if (!(o.lod_pixels >= 0.25 && o.lod_pixels <= 64))
    throw Error(fmt::format("--lod-pixels must be in [0.25, 64], got {}", o.lod_pixels));
  // At most 1 TiB (2^20 MiB): the byte count must stay exact in the size checks it feeds.
  if (!(o.list_budget_mib >= 1 && o.list_budget_mib <= 1048576))
    throw Error(fmt::format("--list-budget must be in 1..1048576 MiB, got {}", o.list_budget_mib));
  if (!(o.layer_budget_mib >= 1 && o.layer_budget_mib <= 1048576))
    throw Error(fmt::format("--layer-budget must be in 1..1048576 MiB, got {}", o.layer_budget_mib));
  if (o.samples != 1 && o.samples != 4 && o.samples != 9 && o.samples != 16)
    throw Error(fmt::format("--samples must be 1, 4, 9 or 16 (a square supersampling grid), got {}", o.samples));
  const ReliabilityParams& p = o.reliability;
  // Bounded: beyond an exponent of 100 every weight under 1 underflows in float, and with it the
  // ranking; a tolerance beyond 1000 noise sigmas or pixel footprints accepts everything.
  for (auto [name, v] : {std::pair{"--alpha", p.alpha}, {"--beta", p.beta}, {"--gamma", p.gamma}, {"--delta", p.delta}})
    if (!(v >= 0 && v <= 100)) throw Error(fmt::format("{} must be an exponent in 0..100, got {}", name, v));
  if (!(p.k_tau >= 0 && p.k_tau <= 1000)) throw Error(fmt::format("--k-tau must be in 0..1000, got {}", p.k_tau));
  if (!(p.c_tau >= 0 && p.c_tau <= 1000)) throw Error(fmt::format("--c-tau must be in 0..1000, got {}", p.c_tau));
  if (!(o.xray_opacity > 0 && o.xray_opacity <= 1))
    throw Error(fmt::format("--xray-opacity must be in (0, 1], got {}", o.xray_opacity));
  for (int k : o.exclude_scans)
    if (k < 0) throw Error(fmt::format("--exclude-scan {}: scan indices are 0-based and >= 0", k));
}

}  // namespace texel::render
