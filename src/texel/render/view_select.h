#pragma once
// Which camera a command renders from: `scan:K` (scan K's colour camera), `test:K` (a view of
// transforms_test.json), or a camera file; optionally at another size (DESIGN.md §3 rule).
#include <filesystem>
#include <optional>
#include <string>

#include "texel/model/texel_image.h"

namespace texel::render {

// "scan:K" or "test:K" (0-based); throws texel::Error naming the dataset when K is out of range.
CameraView select_view(const TexelModel& model, const std::string& spec);

// The view a command takes when none is named: test:0 when there are test views, else scan:0.
std::string default_view_spec(const TexelModel& model);

// K of "scan:K" / "test:K": plain digits only ("+1", " 1", "-0" are slips); nullopt otherwise.
std::optional<size_t> parse_view_index(const std::string& digits);

// The view at width x height, keeping the vertical field of view (0 keeps that dimension;
// only one given keeps the aspect ratio).
CameraView resize_view(const CameraView& view, int width, int height);

// Throws unless --width and --height are 0 (the view's) or 1..16384.
void check_render_size(int width, int height);

}  // namespace texel::render
