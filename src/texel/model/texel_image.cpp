#include "texel/model/texel_image.h"

#include <algorithm>
#include <cmath>

#include "texel/core/error.h"

namespace texel {

double RangeNoise::total(double r, double theta) const {
  return sigma0 + sigma1 * r * r + r * theta / std::sqrt(12.0);
}

Vec3d TexelImage::unit_ray(int u, int v) const {
  if (grid.model == DepthModel::Xyz) return xyz_rays[index(u, v)].cast<double>();
  return grid.unit_ray(u, v);
}

Vec3d TexelImage::point_world(int u, int v) const {
  const Vec3d p = point_sensor(u, v);
  return (world_from_sensor() * p.homogeneous()).head<3>();
}

std::optional<Vec2d> TexelImage::color_pixel(const Vec3d& p_sensor) const {
  const Vec3d p_color = (color_from_depth * p_sensor.homogeneous()).head<3>();
  return color_intrinsics.project(p_color);
}

size_t TexelImage::valid_count() const {
  return static_cast<size_t>(std::count_if(range.begin(), range.end(), [](float r) { return is_return(r); }));
}

// Median angle between horizontally and vertically neighbouring rays.
static double measured_pitch(const TexelImage& s) {
  std::vector<double> angles;
  const int step = std::max(1, std::max(s.grid.w, s.grid.h) / 128);
  for (int v = 0; v + 1 < s.grid.h; v += step)
    for (int u = 0; u + 1 < s.grid.w; u += step) {
      if (!s.valid(u, v)) continue;
      const Vec3d a = s.unit_ray(u, v);
      // From the chord, not acos of the dot product: for rays a milliradian apart acos amplifies
      // the float rounding of the stored rays to several per cent (a dataset written and read
      // again changed its pitch by 3 %).
      auto angle = [&](const Vec3d& b) { return 2 * std::asin(std::min(1.0, 0.5 * (a - b).norm())); };
      if (s.valid(u + 1, v)) angles.push_back(angle(s.unit_ray(u + 1, v)));
      if (s.valid(u, v + 1)) angles.push_back(angle(s.unit_ray(u, v + 1)));
    }
  if (angles.empty()) return 1e-3;
  std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
  return std::max(angles[angles.size() / 2], 1e-6);
}

void TexelImage::finalize() {
  TEXEL_CHECK(grid.w > 0 && grid.h > 0, "empty range grid");
  TEXEL_CHECK(range.size() == static_cast<size_t>(grid.w) * grid.h, "range size mismatch");
  if (grid.model == DepthModel::Xyz) {
    TEXEL_CHECK(xyz_rays.size() == range.size(), "xyz ray count mismatch");
    theta = measured_pitch(*this);
  } else {
    theta = grid.angular_pitch();
  }
}

void TexelModel::finalize() {
  bounds = Aabb{};
  std::vector<float> all;
  for (auto& s : scans) {
    if (s.theta == 0) s.finalize();
    const Mat4d m = s.world_from_sensor();
    for (int v = 0; v < s.grid.h; ++v)
      for (int u = 0; u < s.grid.w; ++u) {
        const float r = s.range[s.index(u, v)];
        if (!is_return(r)) continue;
        bounds.add((m * s.point_sensor(u, v).homogeneous()).head<3>());
        all.push_back(r);
      }
  }
  if (all.empty()) {
    r_1 = 1.0;
    return;
  }
  const size_t k = all.size() / 100;
  std::nth_element(all.begin(), all.begin() + k, all.end());
  r_1 = all[k];
}

CameraView TexelModel::scan_view(size_t k) const {
  const TexelImage& s = scans.at(k);
  CameraView v;
  v.name = s.name;
  v.intrinsics = s.color_intrinsics;
  // A range-only scan's stand-in camera is 2x2 (it only has to see every point): its view is
  // rendered at the range grid's height instead, with the same field of view (DESIGN.md §3 rule).
  if (s.color_placeholder && s.grid.h > v.intrinsics.h) {
    const int h = s.grid.h;
    const int w = std::max(1, static_cast<int>(std::lround(static_cast<double>(h) * v.intrinsics.w / v.intrinsics.h)));
    v.intrinsics = v.intrinsics.resized_keep_vfov(w, h);
  }
  v.world_from_camera = s.world_from_color;
  v.color_path = s.color_path;
  return v;
}

}  // namespace texel
