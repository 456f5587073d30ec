#include "texel/render/view_select.h"

#include <cmath>

#include <fmt/format.h>

#include "texel/core/plural.h"
#include "texel/core/error.h"

namespace texel::render {

std::optional<size_t> parse_view_index(const std::string& digits) {
  if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
  return static_cast<size_t>(std::stoul(digits));
}

std::string default_view_spec(const TexelModel& model) { return model.test_views.empty() ? "scan:0" : "test:0"; }

CameraView select_view(const TexelModel& model, const std::string& spec) {
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  long k = -1;
  if (colon != std::string::npos)
    if (const auto i = parse_view_index(spec.substr(colon + 1))) k = static_cast<long>(*i);
  if ((kind != "scan" && kind != "test") || k < 0)
    throw Error(fmt::format("--view '{}': expected scan:K or test:K with K >= 0", spec));
  if (kind == "scan") {
    if (static_cast<size_t>(k) >= model.scans.size())
      fail(model.root, fmt::format("--view {}: the dataset has {} (0-based)", spec, counted(model.scans.size(), "scan")));
    return model.scan_view(static_cast<size_t>(k));
  }
  if (model.test_views.empty())
    fail(model.root, fmt::format("--view {}: the dataset has no test views (no transforms_test.json, or one without "
                                 "frames); use scan:K", spec));
  if (static_cast<size_t>(k) >= model.test_views.size())
    fail(model.root, fmt::format("--view {}: the dataset has {} (0-based)", spec, counted(model.test_views.size(), "test view")));
  return model.test_views[static_cast<size_t>(k)];
}

void check_render_size(int width, int height) {
  // One wording for render, eval, bench: 0 keeps the view's size (or its aspect).
  for (const auto& [flag, v] : {std::pair<const char*, int>{"--width", width}, {"--height", height}})
    if (v < 0 || v > 16384) throw Error(fmt::format("{} must be in 1..16384 (0: the view's), got {}", flag, v));
}

CameraView resize_view(const CameraView& view, int width, int height) {
  check_render_size(width, height);
  const Intrinsics& k = view.intrinsics;
  if (width == 0 && height == 0) {
    if (k.w > 16384 || k.h > 16384)
      throw Error(fmt::format("view {} is {}x{}, beyond the render limit of 16384: give --width or --height", view.name,
                              k.w, k.h));
    return view;
  }
  const bool one = width == 0 || height == 0;
  const char* given = width == 0 ? "--height" : "--width";
  if (height == 0) height = static_cast<int>(std::lround(static_cast<double>(width) * k.h / k.w));
  if (width == 0) width = static_cast<int>(std::lround(static_cast<double>(height) * k.w / k.h));
  if (width > 16384 || height > 16384 || width < 1 || height < 1) {
    if (one)
      throw Error(fmt::format("{} alone keeps view {}'s aspect ratio ({}x{}), which makes the render {}x{}, outside "
                              "1..16384 per side: give both --width and --height, or a smaller size",
                              given, view.name, k.w, k.h, width, height));
    throw Error(fmt::format("render size {}x{} is outside 1..16384", width, height));
  }
  CameraView v = view;
  v.intrinsics = k.resized_keep_vfov(width, height);
  return v;
}

}  // namespace texel::render
