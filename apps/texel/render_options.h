#pragma once
// The renderer's options on the command line, registered once for every command that renders
// (`render`, `eval`, `bench`, `view`): the help text and defaults come from RenderOptions.
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "texel/render/renderer.h"

namespace texel::app {

// What CLI11 fills in; turned into RenderOptions by render_options() after parsing.
struct RenderArgs {
  render::RenderOptions opts;  // numeric fields are bound directly
  std::string mode, compositor, term, background, lod;
};

struct RenderArgsSpec {
  bool with_mode = true;  // eval may register its own (several) modes
  render::Mode default_mode = render::RenderOptions{}.mode;
};

// Registers --mode, --compositor, --samples, --background, --exclude-scan, --alpha/--beta/
// --gamma/--delta, --k-tau, --c-tau, --reliability-term, --lod, --lod-pixels, --max-scans,
// --xray-opacity, --xray-complexity, --list-budget on `app`.
std::shared_ptr<RenderArgs> add_render_options(CLI::App& app, const RenderArgsSpec& spec = {});

// Validates the parsed strings; throws texel::Error with a one-line message on bad input.
render::RenderOptions render_options(const RenderArgs& args);

// Every mode's name, for messages.
inline constexpr const char* kModeNames = "default, scan-id, reliability, best, blend, xray";

// "best,blend": each a mode, none twice, none empty (--modes of eval and bench).
std::vector<render::Mode> parse_mode_list(const std::string& s);

// Warns about options none of the modes renders with (--compositor with default, --reliability-term
// outside reliability, the x-ray options outside xray, the reliability exponents outside best,
// blend and reliability, --lod-pixels with --lod off, --list-budget without fragment lists).
void warn_unused_options(const render::RenderOptions& o, const std::vector<render::Mode>& modes);

// "R,G,B" in 0..1, or 0..255 when any component is above 1.
Eigen::Vector3f parse_background(const std::string& s);

}  // namespace texel::app
