#pragma once
// sRGB encoding of linear light, shared by synth's images and the renderer's lens resampling.
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace texel {

// Linear light in [0, 1] (clamped) to 8-bit sRGB (the standard piecewise curve).
inline uint8_t linear_to_srgb8(float linear) {
  const double c = std::clamp(static_cast<double>(linear), 0.0, 1.0);
  const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055;
  return static_cast<uint8_t>(std::lround(s * 255));
}

// An sRGB value in [0, 1] to linear light (the standard piecewise curve's inverse).
inline float srgb_to_linear(float v) { return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f); }

}  // namespace texel
