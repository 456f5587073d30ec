#include "texel/core/lens.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "texel/core/error.h"

namespace texel {

namespace {
constexpr float kNone = -1e6f;  // a map position far outside any canvas (cv::remap: border)
constexpr double kMargin = 2;   // canvas pixels around the undistorted field (bilinear support)
constexpr int kMaxCanvas = 16384;
}  // namespace

LensWarp plan_lens_warp(const Intrinsics& distorted, int oversample, double max_scale) {
  TEXEL_CHECK(distorted.w > 0 && distorted.h > 0 && oversample >= 1 && oversample <= 8, "lens warp of an empty view");
  // The sub-sample grid as a camera of its own (scaled_to keeps the normalised distortion).
  const Intrinsics k = distorted.scaled_to(distorted.w * oversample, distorted.h * oversample);
  const size_t n = static_cast<size_t>(k.w) * k.h;
  std::vector<Vec2d> xu(n);
  std::vector<char> ok(n, 0);
  // A Newton solve per sub-sample (millions for a supersampled HD view): rows in parallel, each
  // row's extent kept for the reduction below.
  std::vector<std::array<double, 4>> row_box(static_cast<size_t>(k.h), {1e300, -1e300, 1e300, -1e300});
  const double fold = k.distortion.fold_radius();
  tbb::parallel_for(0, k.h, [&](int v) {
    std::array<double, 4>& b = row_box[static_cast<size_t>(v)];
    for (int u = 0; u < k.w; ++u) {
      const Vec2d xd((u + 0.5 - k.cx) / k.fx, (v + 0.5 - k.cy) / k.fy);
      const std::optional<Vec2d> x = k.distortion.undistort(xd, fold);
      if (!x) continue;
      const size_t i = static_cast<size_t>(v) * k.w + u;
      xu[i] = *x;
      ok[i] = 1;
      b = {std::min(b[0], x->x()), std::max(b[1], x->x()), std::min(b[2], x->y()), std::max(b[3], x->y())};
    }
  });
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (const auto& b : row_box) {
    xmin = std::min(xmin, b[0]);
    xmax = std::max(xmax, b[1]);
    ymin = std::min(ymin, b[2]);
    ymax = std::max(ymax, b[3]);
  }
  LensWarp warp;
  warp.output = distorted;
  warp.oversample = oversample;
  warp.no_ray = static_cast<size_t>(std::count(ok.begin(), ok.end(), 0));
  warp.map_x.assign(n, kNone);
  warp.map_y.assign(n, kNone);
  if (xmin > xmax) {  // no pixel has an undistorted ray: a 1x1 canvas that nothing samples
    warp.pinhole = Intrinsics{k.fx, k.fy, 0.5, 0.5, 1, 1, {}};
    return warp;
  }
  // The smallest spacing of neighbouring sub-samples on a canvas at the output's focal length:
  // below 1 the lens magnifies there (pincushion) and the canvas needs that much more density.
  double spacing = 1e300;
  for (int v = 0; v < k.h; ++v)
    for (int u = 0; u < k.w; ++u) {
      const size_t i = static_cast<size_t>(v) * k.w + u;
      if (!ok[i]) continue;
      if (u + 1 < k.w && ok[i + 1]) spacing = std::min(spacing, std::abs(xu[i + 1].x() - xu[i].x()) * k.fx);
      if (v + 1 < k.h && ok[i + k.w]) spacing = std::min(spacing, std::abs(xu[i + k.w].y() - xu[i].y()) * k.fy);
    }
  // Down to 0.9 the canvas stays at the output's density: sub-samples then keep to canvas pixel
  // centres where the lens barely bends (see below), worth more than a tenth of resolution.
  double s = spacing < 0.9 ? std::min(max_scale, 1 / std::max(spacing, 1e-9)) : 1.0;
  auto size = [&](double scale, double f, double lo, double hi) {  // in double: the box may be huge
    return std::ceil((hi - lo) * f * scale + 2 * kMargin);
  };
  // At least 256 x 256 pixels: the 2-pixel margins alone outgrew max_scale^2 times a tiny view's
  // sub-samples (a 2x2 view's 16), and the shrink then drew its canvas at a seventh of its focal
  // length, leaving the view uncovered (sweep 29).
  const double cap = std::max(max_scale * max_scale * static_cast<double>(n), 65536.0);
  for (int it = 0; it < 8; ++it) {
    const double cw = size(s, k.fx, xmin, xmax), ch = size(s, k.fy, ymin, ymax);
    const double shrink = std::min({1.0, std::sqrt(cap / (cw * ch)), kMaxCanvas / cw, kMaxCanvas / ch});
    if (shrink >= 1) break;
    s *= shrink * 0.999;
  }
  Intrinsics& p = warp.pinhole;
  p.fx = k.fx * s;
  p.fy = k.fy * s;
  // The principal point a whole number of pixels from the sub-sample grid's (scaled): where the
  // lens barely bends, sub-samples then sit on canvas pixel centres and bilinear is exact, not
  // a blur of up to half a canvas pixel.
  p.cx = k.cx * s + std::ceil(kMargin - xmin * p.fx - k.cx * s);
  p.cy = k.cy * s + std::ceil(kMargin - ymin * p.fy - k.cy * s);
  p.w = static_cast<int>(std::clamp(std::ceil(xmax * p.fx + p.cx + kMargin), 1.0, double(kMaxCanvas)));
  p.h = static_cast<int>(std::clamp(std::ceil(ymax * p.fy + p.cy + kMargin), 1.0, double(kMaxCanvas)));
  for (size_t i = 0; i < n; ++i) {
    if (!ok[i]) continue;
    // camera.h puts pixel centres at +0.5, cv::remap at integers.
    warp.map_x[i] = static_cast<float>(p.fx * xu[i].x() + p.cx - 0.5);
    warp.map_y[i] = static_cast<float>(p.fy * xu[i].y() + p.cy - 0.5);
  }
  return warp;
}

ImageF warp_range_z(const LensWarp& warp, const ImageF& canvas) {
  TEXEL_CHECK(canvas.w == warp.pinhole.w && canvas.h == warp.pinhole.h && canvas.c == 2 && warp.oversample == 1,
              "lens warp: a range and z canvas of the warp's size, one sample per pixel");
  const ImageF nearest = warp_image(warp, canvas, true);
  const Intrinsics& p = warp.pinhole;
  ImageF out = nearest;
  const size_t n = static_cast<size_t>(out.w) * out.h;
  for (size_t i = 0; i < n; ++i) {
    const float mx = warp.map_x[i], my = warp.map_y[i];  // cv::remap units: centres at integers
    const int x0 = static_cast<int>(std::floor(mx)), y0 = static_cast<int>(std::floor(my));
    if (x0 < 0 || y0 < 0 || x0 + 1 >= canvas.w || y0 + 1 >= canvas.h) continue;
    const float z[4] = {canvas.at(x0, y0, 1), canvas.at(x0 + 1, y0, 1), canvas.at(x0, y0 + 1, 1),
                        canvas.at(x0 + 1, y0 + 1, 1)};
    const float lo = std::min({z[0], z[1], z[2], z[3]}), hi = std::max({z[0], z[1], z[2], z[3]});
    if (!(lo > 0) || hi > 1.05f * lo) continue;  // a hole or a depth edge: the nearest pixel's
    const double fx = mx - x0, fy = my - y0;
    const double q = (1 - fy) * ((1 - fx) / z[0] + fx / z[1]) + fy * ((1 - fx) / z[2] + fx / z[3]);
    const double zi = 1 / q;
    // The output pixel's undistorted ray through the canvas position (camera.h: centres at +0.5).
    const double xu = (mx + 0.5 - p.cx) / p.fx, yu = (my + 0.5 - p.cy) / p.fy;
    out.data[2 * i] = static_cast<float>(zi * std::sqrt(1 + xu * xu + yu * yu));
    out.data[2 * i + 1] = static_cast<float>(zi);
  }
  return out;
}

ImageF warp_image(const LensWarp& warp, const ImageF& canvas, bool nearest) {
  TEXEL_CHECK(canvas.w == warp.pinhole.w && canvas.h == warp.pinhole.h && canvas.c >= 1 && canvas.c <= 4,
              "lens warp: the canvas image has another size than the warp's canvas");
  const int w = warp.output.w * warp.oversample, h = warp.output.h * warp.oversample;
  ImageF out(w, h, canvas.c);
  const cv::Mat src(canvas.h, canvas.w, CV_32FC(canvas.c), const_cast<float*>(canvas.data.data()));
  cv::Mat dst(h, w, CV_32FC(canvas.c), out.data.data());
  const cv::Mat mx(h, w, CV_32FC1, const_cast<float*>(warp.map_x.data()));
  const cv::Mat my(h, w, CV_32FC1, const_cast<float*>(warp.map_y.data()));
  cv::remap(src, dst, mx, my, nearest ? cv::INTER_NEAREST : cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  TEXEL_CHECK(dst.data == reinterpret_cast<uchar*>(out.data.data()), "lens warp: cv::remap reallocated its output");
  if (warp.oversample == 1) return out;
  ImageF pixels(warp.output.w, warp.output.h, canvas.c);
  if (nearest && canvas.c == 4) {
    // Labels (premultiplied colour, coverage): the colour most covered sub-samples of the block
    // show (the first of them on a tie), at the block's mean coverage; a mean would be no label.
    const int o = warp.oversample, n = o * o;
    std::vector<std::array<float, 3>> label(static_cast<size_t>(n));
    std::vector<char> covered(static_cast<size_t>(n));
    for (int y = 0; y < pixels.h; ++y)
      for (int x = 0; x < pixels.w; ++x) {
        float coverage = 0;
        for (int k = 0; k < n; ++k) {
          const float* in = &out.data[4 * (static_cast<size_t>(y * o + k / o) * w + static_cast<size_t>(x * o + k % o))];
          coverage += in[3];
          covered[k] = in[3] > 0;
          for (int c = 0; c < 3; ++c) label[k][c] = covered[k] ? in[c] / in[3] : 0.0f;
        }
        int best = -1, votes = 0;
        for (int k = 0; k < n; ++k) {
          if (!covered[k]) continue;
          int count = 0;
          for (int j = 0; j < n; ++j) count += covered[j] && label[j] == label[k];
          if (count > votes) best = k, votes = count;
        }
        float* px = &pixels.data[4 * (static_cast<size_t>(y) * pixels.w + x)];
        const float a = coverage / static_cast<float>(n);
        for (int c = 0; c < 3; ++c) px[c] = best >= 0 ? label[best][c] * a : 0.0f;
        px[3] = a;
      }
    return pixels;
  }
  // INTER_AREA at an integer factor is the exact box average of each o x o block.
  cv::Mat small(pixels.h, pixels.w, CV_32FC(canvas.c), pixels.data.data());
  cv::resize(dst, small, small.size(), 0, 0, cv::INTER_AREA);
  TEXEL_CHECK(small.data == reinterpret_cast<uchar*>(pixels.data.data()), "lens warp: cv::resize reallocated its output");
  return pixels;
}

}  // namespace texel
