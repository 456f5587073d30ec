#include "texel/eval/metrics.h"

#include <array>
#include <cmath>
#include <limits>

#include "texel/core/error.h"

namespace texel::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_pair(const ImageU8& a, const ImageU8& b, const ImageU8* mask) {
  TEXEL_CHECK(a.w == b.w && a.h == b.h, "metric inputs differ in size");
  TEXEL_CHECK((a.c == 3 || a.c == 4) && (b.c == 3 || b.c == 4), "metric inputs must be RGB or RGBA");
  TEXEL_CHECK(!mask || (mask->w == a.w && mask->h == a.h && mask->c == 1), "mask must be 1-channel, same size");
}

bool inside(const ImageU8* mask, int x, int y) { return !mask || mask->at(x, y) != 0; }

// The 11-tap Gaussian of sigma 1.5 (radius 5 = int(3.5 sigma + 0.5)), normalised to sum 1.
constexpr int kRadius = 5;
std::array<double, 2 * kRadius + 1> gaussian_taps() {
  std::array<double, 2 * kRadius + 1> g{};
  double sum = 0;
  for (int i = -kRadius; i <= kRadius; ++i) sum += g[i + kRadius] = std::exp(-0.5 * i * i / (1.5 * 1.5));
  for (double& v : g) v /= sum;
  return g;
}

// Separable Gaussian blur of a w x h double plane; the window is truncated at the border and
// renormalised by the weight that fell inside the image.
std::vector<double> blur(const std::vector<double>& in, int w, int h) {
  static const auto g = gaussian_taps();
  std::vector<double> tmp(in.size()), out(in.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0, ws = 0;
      for (int k = -kRadius; k <= kRadius; ++k) {
        const int xx = x + k;
        if (xx < 0 || xx >= w) continue;
        s += g[k + kRadius] * in[static_cast<size_t>(y) * w + xx];
        ws += g[k + kRadius];
      }
      tmp[static_cast<size_t>(y) * w + x] = s / ws;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0, ws = 0;
      for (int k = -kRadius; k <= kRadius; ++k) {
        const int yy = y + k;
        if (yy < 0 || yy >= h) continue;
        s += g[k + kRadius] * tmp[static_cast<size_t>(yy) * w + x];
        ws += g[k + kRadius];
      }
      out[static_cast<size_t>(y) * w + x] = s / ws;
    }
  return out;
}

}  // namespace

ImageU8 composite_on_black(const ImageU8& img) {
  TEXEL_CHECK(img.c == 3 || img.c == 4, "composite_on_black needs RGB or RGBA");
  if (img.c == 3) return img;
  ImageU8 out(img.w, img.h, 3);
  for (int y = 0; y < img.h; ++y)
    for (int x = 0; x < img.w; ++x) {
      const unsigned a = img.at(x, y, 3);
      // round(c a / 255): c a / 255 is never exactly k + 1/2 (255 is odd), so +127 rounds it.
      for (int ch = 0; ch < 3; ++ch) out.at(x, y, ch) = static_cast<uint8_t>((img.at(x, y, ch) * a + 127) / 255);
    }
  return out;
}

ImageU8 alpha_mask(const ImageU8& img) {
  ImageU8 m(img.w, img.h, 1, 255);
  if (img.c != 4) return m;
  for (int y = 0; y < img.h; ++y)
    for (int x = 0; x < img.w; ++x) m.at(x, y) = img.at(x, y, 3) > 127 ? 255 : 0;
  return m;
}

size_t mask_count(const ImageU8* mask, int w, int h) {
  if (!mask) return static_cast<size_t>(w) * h;
  size_t n = 0;
  for (uint8_t v : mask->data) n += v != 0;
  return n;
}

double mse(const ImageU8& a, const ImageU8& b, const ImageU8* mask) {
  check_pair(a, b, mask);
  const ImageU8 ca = composite_on_black(a), cb = composite_on_black(b);
  double sum = 0;
  size_t n = 0;
  for (int y = 0; y < a.h; ++y)
    for (int x = 0; x < a.w; ++x) {
      if (!inside(mask, x, y)) continue;
      ++n;
      for (int ch = 0; ch < 3; ++ch) {
        const double d = double(ca.at(x, y, ch)) - double(cb.at(x, y, ch));
        sum += d * d;
      }
    }
  return n == 0 ? kNaN : sum / (3.0 * static_cast<double>(n));
}

double psnr(const ImageU8& a, const ImageU8& b, const ImageU8* mask) {
  const double e = mse(a, b, mask);
  if (std::isnan(e)) return kNaN;
  if (e == 0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(255.0 * 255.0 / e);
}

ImageF ssim_map(const ImageU8& a, const ImageU8& b) {
  check_pair(a, b, nullptr);
  const ImageU8 ca = composite_on_black(a), cb = composite_on_black(b);
  const int w = a.w, h = a.h;
  const size_t n = static_cast<size_t>(w) * h;
  const double c1 = (0.01 * 255) * (0.01 * 255), c2 = (0.03 * 255) * (0.03 * 255);
  std::vector<double> acc(n, 0.0);
  std::vector<double> x(n), y(n), xx(n), yy(n), xy(n);
  for (int ch = 0; ch < 3; ++ch) {
    for (size_t i = 0; i < n; ++i) {
      x[i] = ca.data[i * 3 + ch];
      y[i] = cb.data[i * 3 + ch];
      xx[i] = x[i] * x[i];
      yy[i] = y[i] * y[i];
      xy[i] = x[i] * y[i];
    }
    const auto mx = blur(x, w, h), my = blur(y, w, h);
    const auto mxx = blur(xx, w, h), myy = blur(yy, w, h), mxy = blur(xy, w, h);
    for (size_t i = 0; i < n; ++i) {
      const double vx = mxx[i] - mx[i] * mx[i], vy = myy[i] - my[i] * my[i], cxy = mxy[i] - mx[i] * my[i];
      const double s = ((2 * mx[i] * my[i] + c1) * (2 * cxy + c2)) /
                       ((mx[i] * mx[i] + my[i] * my[i] + c1) * (vx + vy + c2));
      acc[i] += s;
    }
  }
  ImageF out(w, h, 1);
  for (size_t i = 0; i < n; ++i) out.data[i] = static_cast<float>(acc[i] / 3.0);
  return out;
}

double ssim(const ImageU8& a, const ImageU8& b, const ImageU8* mask) {
  check_pair(a, b, mask);
  const ImageF m = ssim_map(a, b);
  double sum = 0;
  size_t cnt = 0;
  for (int y = 0; y < a.h; ++y)
    for (int x = 0; x < a.w; ++x) {
      if (!inside(mask, x, y)) continue;
      sum += m.at(x, y);
      ++cnt;
    }
  if (cnt == 0) return kNaN;
  return sum / static_cast<double>(cnt);
}

double coverage(const ImageU8& rendered, const ImageU8* mask) {
  TEXEL_CHECK(!mask || (mask->w == rendered.w && mask->h == rendered.h), "mask size differs");
  size_t in = 0, covered = 0;
  for (int y = 0; y < rendered.h; ++y)
    for (int x = 0; x < rendered.w; ++x) {
      if (!inside(mask, x, y)) continue;
      ++in;
      covered += rendered.c != 4 || rendered.at(x, y, 3) > 127;
    }
  return in == 0 ? kNaN : static_cast<double>(covered) / static_cast<double>(in);
}

}  // namespace texel::eval
