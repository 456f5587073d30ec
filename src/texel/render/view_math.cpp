#include "texel/render/view_math.h"

#include <cmath>

namespace texel::render {

Mat4d clip_from_camera(const Intrinsics& k, double near) {
  Mat4d m = Mat4d::Zero();
  m(0, 0) = 2 * k.fx / k.w;
  m(0, 2) = 1 - 2 * k.cx / k.w;
  m(1, 1) = 2 * k.fy / k.h;
  m(1, 2) = 2 * k.cy / k.h - 1;
  m(2, 3) = near;
  m(3, 2) = -1;
  return m;
}

Eigen::Vector3f srgb_to_linear(const Eigen::Vector3f& c) {
  Eigen::Vector3f out;
  for (int i = 0; i < 3; ++i) {
    const float v = c[i];
    out[i] = v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
  }
  return out;
}

}  // namespace texel::render
