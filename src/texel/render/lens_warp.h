#pragma once
// The renderer's eye through a distorting lens (core/lens.h): its pinhole canvas's render
// resampled into the distorted view.
#include "texel/core/lens.h"
#include "texel/render/renderer.h"

namespace texel::render {

// Straight-alpha sRGB colour and z-depth (RenderResult) are resampled premultiplied in linear
// light, so colour and depth are averages over the covered part of each pixel as the resolve's
// are; pixels the lens has no ray for, or beyond the canvas, are uncovered (background, alpha 0).
// nearest: labels that must not mix (scan-id colours; the depth stays bilinear).
RenderResult apply_lens_warp(const LensWarp& warp, const RenderResult& pinhole, const Eigen::Vector3f& background,
                             bool nearest = false);

}  // namespace texel::render
