#pragma once
// Pictures of an evaluation: labelled side-by-side panels and error heat-maps.
#include <string>
#include <utility>
#include <vector>

#include "texel/core/image.h"

namespace texel::eval {

// The error of the heat-map's brightest colour: mean absolute RGB difference in 8-bit units.
constexpr double kHeatmapMaxError = 64.0;

// Per pixel the mean absolute RGB difference of two RGB8 images, 0..kHeatmapMaxError mapped
// through the inferno colour map; pixels outside the mask are dark grey. Result: RGB8.
ImageU8 error_heatmap(const ImageU8& a, const ImageU8& b, const ImageU8& mask);

// Panels of equal size (RGB8) side by side, each with its label in a strip above it. RGB8.
ImageU8 side_by_side(const std::vector<std::pair<std::string, ImageU8>>& panels);

}  // namespace texel::eval
