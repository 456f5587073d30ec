#include "texel/render/lens_warp.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "texel/core/error.h"
#include "texel/core/srgb.h"
#include "texel/render/view_math.h"

namespace texel::render {

RenderResult apply_lens_warp(const LensWarp& warp, const RenderResult& pinhole, const Eigen::Vector3f& background,
                             bool nearest) {
  const Intrinsics& pk = warp.pinhole;
  TEXEL_CHECK(pinhole.rgba.w == pk.w && pinhole.rgba.h == pk.h && pinhole.rgba.c == 4 && pinhole.depth.c == 1 &&
                  pinhole.depth.w == pk.w && pinhole.depth.h == pk.h,
              "lens warp: the pinhole render has another size than its canvas");
  std::array<float, 256> linear{};
  for (int i = 0; i < 256; ++i) linear[i] = srgb_to_linear(Eigen::Vector3f::Constant(i / 255.0f))[0];
  // Premultiplied linear colour, coverage, and depth times coverage with its own coverage: depth is
  // no label, so it is resampled bilinearly at every sub-sample's ray in every mode.
  ImageF src(pk.w, pk.h, 4), src_depth(pk.w, pk.h, 2);
  for (size_t i = 0; i < pinhole.depth.data.size(); ++i) {
    const uint8_t* in = &pinhole.rgba.data[4 * i];
    const float a = in[3] / 255.0f;
    for (int c = 0; c < 3; ++c) src.data[4 * i + c] = linear[in[c]] * a;
    src.data[4 * i + 3] = a;
    src_depth.data[2 * i] = pinhole.depth.data[i] * a;
    src_depth.data[2 * i + 1] = a;
  }
  const ImageF color = warp_image(warp, src, nearest), depth = warp_image(warp, src_depth);
  const int w = warp.output.w, h = warp.output.h;
  TEXEL_CHECK(color.w == w && color.h == h, "lens warp: output size");
  RenderResult r;
  r.rgba = ImageU8(w, h, 4);
  r.depth = ImageF(w, h, 1);
  r.gpu_ms = pinhole.gpu_ms;
  uint8_t bg[3];
  for (int c = 0; c < 3; ++c) bg[c] = static_cast<uint8_t>(std::lround(std::clamp(background[c], 0.0f, 1.0f) * 255));
  for (size_t i = 0; i < r.depth.data.size(); ++i) {
    const float* in = &color.data[4 * i];
    uint8_t* out = &r.rgba.data[4 * i];
    const float a = in[3];
    const long a8 = std::lround(std::clamp(a, 0.0f, 1.0f) * 255);
    if (a8 == 0) {  // uncovered, as the resolve writes it
      std::copy_n(bg, 3, out);
      continue;
    }
    for (int c = 0; c < 3; ++c) out[c] = linear_to_srgb8(in[c] / a);
    out[3] = static_cast<uint8_t>(a8);
    const float da = depth.data[2 * i + 1];
    r.depth.data[i] = da > 0 ? depth.data[2 * i] / da : 0.0f;
  }
  return r;
}

}  // namespace texel::render
