#include "texel/synth/sensor.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "texel/core/error.h"
#include "texel/synth/rng.h"

namespace texel::synth {

int beam_radius(double beam_sigma, int m) {
  if (beam_sigma <= 0) return 0;
  return std::max(1, static_cast<int>(std::ceil(3 * beam_sigma * m)));
}

int beam_oversample(double beam_sigma, int w, int h, int max_oversample, int max_size) {
  if (beam_sigma <= 0) return 1;
  int m = std::max(3, static_cast<int>(std::ceil(2.0 / beam_sigma)));
  m = std::min(m, std::max(1, max_oversample));
  m = std::min(m, std::max(1, max_size / std::max(w, h)));
  if (m % 2 == 0) --m;
  // The high-resolution render carries a margin of one footprint radius on every side.
  while (m > 1 && m * std::max(w, h) + 2 * beam_radius(beam_sigma, m) > max_size) m -= 2;
  return std::max(m, 1);
}

ImageF beam_footprint(const ImageF& hi, int w, int h, int m, double beam_sigma, double max_range, int pad) {
  TEXEL_CHECK(hi.w == w * m + 2 * pad && hi.h == h * m + 2 * pad, "high-resolution range image has the wrong size");
  const double s = beam_sigma * m;  // sigma in high-resolution samples
  const int radius = beam_radius(beam_sigma, m);
  std::vector<double> kernel(static_cast<size_t>(2 * radius + 1));
  for (int d = -radius; d <= radius; ++d) kernel[static_cast<size_t>(d + radius)] = std::exp(-0.5 * d * d / (s * s));
  const double limit = max_range > 0 ? max_range : std::numeric_limits<double>::infinity();
  ImageF out(w, h, 1, 0.0f);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      // With m odd, high-resolution sample (c, r) has its centre on this pixel's centre.
      const int c = pad + u * m + m / 2, r = pad + v * m + m / 2;
      double sum_w = 0, sum_hit = 0, sum_range = 0;
      for (int j = std::max(0, r - radius); j <= std::min(hi.h - 1, r + radius); ++j) {
        const double wy = kernel[static_cast<size_t>(j - r + radius)];
        for (int i = std::max(0, c - radius); i <= std::min(hi.w - 1, c + radius); ++i) {
          const double wgt = wy * kernel[static_cast<size_t>(i - c + radius)];
          sum_w += wgt;
          const double range = hi.at(i, j, 0);
          if (range > 0 && range <= limit) {
            sum_hit += wgt;
            sum_range += wgt * range;
          }
        }
      }
      // Samples outside the (padded) image are outside the footprint (it is renormalised over
      // the rest); with pad >= the radius the footprint is never cut.
      if (sum_hit >= 0.5 * sum_w && sum_hit > 0) out.at(u, v) = static_cast<float>(sum_range / sum_hit);
    }
  return out;
}

ImageF simulate_ladar(const SceneRenderer& renderer, const Intrinsics& k, const Mat4d& world_from_sensor,
                      const LadarOptions& opts, uint64_t seed) {
  ImageF range;
  if (opts.beam_sigma <= 0) {
    const ImageF hit = renderer.range(k, world_from_sensor);
    range = ImageF(k.w, k.h, 1, 0.0f);
    for (size_t i = 0; i < range.data.size(); ++i) {
      const float r = hit.data[2 * i];
      if (r > 0 && (opts.max_range <= 0 || r <= opts.max_range)) range.data[i] = r;
    }
  } else {
    const int m = beam_oversample(opts.beam_sigma, k.w, k.h, opts.max_oversample, renderer.max_size());
    // Rendered with a margin of one footprint radius, so that the beams of border pixels are
    // whole: a footprint cut at the image edge would be lopsided and bias the mean range
    // (towards the centre ray's, i.e. short on a frontal plane).
    const int pad = beam_radius(opts.beam_sigma, m);
    Intrinsics kh = k.scaled_to(k.w * m, k.h * m);
    kh.cx += pad;
    kh.cy += pad;
    kh.w += 2 * pad;
    kh.h += 2 * pad;
    const ImageF hi = renderer.range(kh, world_from_sensor);
    range = beam_footprint(hi, k.w, k.h, m, opts.beam_sigma, opts.max_range, pad);
  }
  Rng rng(seed);
  for (float& r : range.data) {
    const double n = rng.normal(), drop = rng.uniform();
    if (r <= 0) continue;
    const double noisy = r + n * (opts.sigma0 + opts.sigma1 * r * r);
    r = (drop < opts.dropout || noisy <= 0) ? 0.0f : static_cast<float>(noisy);
  }
  return range;
}

ImageU8 encode_scan_color(const ImageF& rgba) {
  TEXEL_CHECK(rgba.c == 4, "expected RGBA");
  ImageU8 out(rgba.w, rgba.h, 3);
  for (size_t i = 0; i < static_cast<size_t>(rgba.w) * rgba.h; ++i)
    for (int c = 0; c < 3; ++c) out.data[3 * i + c] = linear_to_srgb8(rgba.data[4 * i + c]);
  return out;
}

ImageU8 encode_truth_color(const ImageF& rgba) {
  TEXEL_CHECK(rgba.c == 4, "expected RGBA");
  ImageU8 out(rgba.w, rgba.h, 4, 0);
  for (size_t i = 0; i < static_cast<size_t>(rgba.w) * rgba.h; ++i) {
    const float a = rgba.data[4 * i + 3];
    const uint8_t a8 = static_cast<uint8_t>(std::lround(std::clamp(a, 0.0f, 1.0f) * 255));
    out.data[4 * i + 3] = a8;
    if (a8 == 0) continue;
    for (int c = 0; c < 3; ++c) out.data[4 * i + c] = linear_to_srgb8(rgba.data[4 * i + c] / a);
  }
  return out;
}

}  // namespace texel::synth
