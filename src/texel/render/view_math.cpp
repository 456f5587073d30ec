#include "texel/render/view_math.h"

#include <array>
#include <cmath>

#include "texel/core/srgb.h"

namespace texel::render {

Mat4d clip_from_camera(const Intrinsics& k, double near, double far) {
  Mat4d m = Mat4d::Zero();
  m(0, 0) = 2 * k.fx / k.w;
  m(0, 2) = 1 - 2 * k.cx / k.w;
  m(1, 1) = 2 * k.fy / k.h;
  m(1, 2) = 2 * k.cy / k.h - 1;
  // z_clip = near (far - t) / (far - near) with t = -z, w_clip = t.
  const bool finite = std::isfinite(far);
  m(2, 2) = finite ? near / (far - near) : 0.0;
  m(2, 3) = finite ? near * far / (far - near) : near;
  m(3, 2) = -1;
  return m;
}

Eigen::Vector3f srgb_to_linear(const Eigen::Vector3f& c) {
  Eigen::Vector3f out;
  for (int i = 0; i < 3; ++i) out[i] = texel::srgb_to_linear(c[i]);
  return out;
}

ImageU8 over_background(const ImageU8& rgba, const Eigen::Vector3f& background) {
  if (rgba.c != 4) return rgba;
  std::array<float, 256> linear{};
  for (int v = 0; v < 256; ++v) linear[size_t(v)] = srgb_to_linear(Eigen::Vector3f::Constant(float(v) / 255.0f))[0];
  const Eigen::Vector3f bg = srgb_to_linear(background);
  ImageU8 out(rgba.w, rgba.h, 3);
  for (size_t i = 0, n = size_t(rgba.w) * size_t(rgba.h); i < n; ++i) {
    const float a = float(rgba.data[4 * i + 3]) / 255.0f;
    for (size_t c = 0; c < 3; ++c)
      out.data[3 * i + c] = a >= 1.0f ? rgba.data[4 * i + c]
                                      : linear_to_srgb8(a * linear[rgba.data[4 * i + c]] + (1 - a) * bg[int(c)]);
  }
  return out;
}

}  // namespace texel::render
