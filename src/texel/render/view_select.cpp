#include "texel/render/view_select.h"

#include <cmath>

#include <fmt/format.h>

#include "texel/core/error.h"

namespace texel::render {

CameraView select_view(const TexelModel& model, const std::string& spec) {
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  long k = -1;
  // K in plain digits: "scan:+1", "scan: 1" and "test:-0" are slips, not indices.
  if (colon != std::string::npos) {
    const std::string num = spec.substr(colon + 1);
    if (!num.empty() && num.size() <= 9 && num.find_first_not_of("0123456789") == std::string::npos) k = std::stol(num);
  }
  if ((kind != "scan" && kind != "test") || k < 0)
    throw Error(fmt::format("--view '{}': expected scan:K or test:K with K >= 0", spec));
  if (kind == "scan") {
    if (static_cast<size_t>(k) >= model.scans.size())
      fail(model.root, fmt::format("--view {}: the dataset has {} scans (0-based)", spec, model.scans.size()));
    return model.scan_view(static_cast<size_t>(k));
  }
  if (static_cast<size_t>(k) >= model.test_views.size())
    fail(model.root, fmt::format("--view {}: the dataset has {} test views (0-based)", spec, model.test_views.size()));
  return model.test_views[static_cast<size_t>(k)];
}

CameraView resize_view(const CameraView& view, int width, int height) {
  if (width < 0) throw Error(fmt::format("--width must be > 0, got {}", width));
  if (height < 0) throw Error(fmt::format("--height must be > 0, got {}", height));
  const Intrinsics& k = view.intrinsics;
  if (width == 0 && height == 0) {
    if (k.w > 16384 || k.h > 16384)
      throw Error(fmt::format("view {} is {}x{}, beyond the render limit of 16384: give --width or --height", view.name,
                              k.w, k.h));
    return view;
  }
  if (height == 0) height = static_cast<int>(std::lround(static_cast<double>(width) * k.h / k.w));
  if (width == 0) width = static_cast<int>(std::lround(static_cast<double>(height) * k.w / k.h));
  if (width > 16384 || height > 16384 || width < 1 || height < 1)
    throw Error(fmt::format("render size {}x{} is outside 1..16384", width, height));
  CameraView v = view;
  v.intrinsics = k.resized_keep_vfov(width, height);
  return v;
}

}  // namespace texel::render
