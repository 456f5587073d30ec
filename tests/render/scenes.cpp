#include "render/scenes.h"

#include <cmath>
#include <random>

#include "texel/io/dataset.h"

namespace texel::test {

namespace {

// Nearest hit of a world ray; returns the distance and the colour there.
bool cast(const Scene& s, const Vec3d& o, const Vec3d& d, double& t_hit, Eigen::Vector3i& color,
          const Eigen::Vector3i* tint) {
  bool hit = false;
  for (const Rect& r : s.rects) {
    if (std::abs(d[r.axis]) < 1e-12) continue;
    const double t = (r.offset - o[r.axis]) / d[r.axis];
    if (!(t > 1e-6) || (hit && t >= t_hit)) continue;
    const Vec3d p = o + t * d;
    const int a = (r.axis + 1) % 3, b = (r.axis + 2) % 3;
    const int lo_a = std::min(a, b), hi_b = std::max(a, b);
    const double pa = p[lo_a], pb = p[hi_b];
    if (pa < r.lo.x() || pa > r.hi.x() || pb < r.lo.y() || pb > r.hi.y()) continue;
    hit = true;
    t_hit = t;
    const long ca = std::lround(std::floor(pa / r.checker)), cb = std::lround(std::floor(pb / r.checker));
    color = ((ca + cb) & 1) ? r.color2 : r.color;
    if (tint) color = *tint;
  }
  return hit;
}

}  // namespace

TexelImage scan_scene(const Scene& scene, const Mat4d& wfc, const CameraSpec& spec, const Eigen::Vector3i* tint) {
  TexelImage s;
  s.name = "scan";
  Intrinsics k;
  k.fx = k.fy = spec.f;
  k.cx = spec.w / 2.0;
  k.cy = spec.h / 2.0;
  k.w = spec.w;
  k.h = spec.h;
  s.color_intrinsics = k;
  s.world_from_color = wfc;
  s.color = ImageU8(spec.w, spec.h, 3);
  ImageF range(spec.w, spec.h, 1, 0.0f);
  std::mt19937 rng(spec.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Vec3d o = wfc.block<3, 1>(0, 3);
  for (int v = 0; v < spec.h; ++v)
    for (int u = 0; u < spec.w; ++u) {
      const Vec3d d = (wfc.block<3, 3>(0, 0) * k.ray(u + 0.5, v + 0.5)).normalized();
      double t = 0;
      Eigen::Vector3i c(0, 0, 0);
      const double n = noise(rng);
      if (!cast(scene, o, d, t, c, tint)) continue;
      range.at(u, v) = static_cast<float>(t + spec.noise * n);
      for (int ch = 0; ch < 3; ++ch) s.color.at(u, v, ch) = static_cast<uint8_t>(c[ch]);
    }
  fill_pinhole_scan(s, range, DepthType::Range, k);
  return s;
}

CameraView make_view(const Mat4d& wfc, int w, int h, double f) {
  CameraView v;
  v.name = "view";
  v.intrinsics.fx = v.intrinsics.fy = f;
  v.intrinsics.cx = w / 2.0;
  v.intrinsics.cy = h / 2.0;
  v.intrinsics.w = w;
  v.intrinsics.h = h;
  v.world_from_camera = wfc;
  return v;
}

TexelModel make_model(std::vector<TexelImage> scans) {
  TexelModel m;
  for (size_t i = 0; i < scans.size(); ++i) scans[i].name = "scan" + std::to_string(i);
  m.scans = std::move(scans);
  m.finalize();
  return m;
}

double psnr_rgb(const ImageU8& a, const ImageU8& b, const std::vector<uint8_t>* mask) {
  double se = 0;
  size_t n = 0;
  for (int y = 0; y < a.h; ++y)
    for (int x = 0; x < a.w; ++x) {
      if (mask && !(*mask)[static_cast<size_t>(y) * a.w + x]) continue;
      for (int c = 0; c < 3; ++c) {
        const double d = double(a.at(x, y, c)) - double(b.at(x, y, c));
        se += d * d;
      }
      ++n;
    }
  if (n == 0) return 0;
  const double mse = se / (3.0 * n);
  return mse <= 1e-12 ? 99.0 : 10 * std::log10(255.0 * 255.0 / mse);
}

int max_abs_diff(const ImageU8& a, const ImageU8& b) {
  int m = 0;
  for (size_t i = 0; i < a.data.size(); ++i) m = std::max(m, std::abs(int(a.data[i]) - int(b.data[i])));
  return m;
}

}  // namespace texel::test
