#pragma once
// CPU-only synthetic scans for the registration tests and benchmark: the inside of a room
// (a 5 x 3 x 4 m box) with two boxes and a sphere on the floor, ray-cast analytically from
// pinhole sensors on a ring looking at the middle, with range noise sigma0 + sigma1 r^2 and a
// checkerboard colour. No GL needed.
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "texel/io/dataset.h"
#include "texel/synth/poses.h"

namespace texel::test {

// `make sanitize` sets TEXEL_SANITIZE_RUN: under ASan + UBSan the KD-tree searches of registration
// run ~10x slower, so the registration tests then refine fewer points (same code, same checks;
// docs/SANITIZE.md).
inline bool sanitize_run() { return std::getenv("TEXEL_SANITIZE_RUN") != nullptr; }

struct AnalyticOptions {
  int scans = 6;
  int w = 160, h = 120;
  double fov_x_deg = 60;
  double sigma0 = 0.002, sigma1 = 0.0015;  // 0 = exact
  DepthType depth_type = DepthType::Range;
  double pose_error_deg = 0, pose_error_m = 0;
  unsigned seed = 1;
  double ring_radius = 1.6, height = 1.5;
  bool plane_only = false;  // only the floor (a degenerate scene)
};

struct AnalyticScene {
  TexelModel model;
  std::vector<Mat4d> truth;  // true world_from_color per scan
};

namespace detail {
inline double ray_box(const Vec3d& o, const Vec3d& d, const Vec3d& lo, const Vec3d& hi, bool inside, Vec3d& n) {
  double tmin = -std::numeric_limits<double>::infinity(), tmax = std::numeric_limits<double>::infinity();
  int amin = 0, amax = 0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < lo[a] || o[a] > hi[a]) return -1;
      continue;
    }
    double t0 = (lo[a] - o[a]) / d[a], t1 = (hi[a] - o[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > tmin) tmin = t0, amin = a;
    if (t1 < tmax) tmax = t1, amax = a;
  }
  if (tmax < tmin) return -1;
  const double t = inside ? tmax : tmin;
  if (t <= 1e-6) return -1;
  const int a = inside ? amax : amin;
  n = Vec3d::Zero();
  n[a] = d[a] > 0 ? -1 : 1;
  return t;
}
}  // namespace detail

inline AnalyticScene make_analytic_scene(const AnalyticOptions& o) {
  AnalyticScene out;
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> normal(0, 1);
  Intrinsics k;
  k.w = o.w;
  k.h = o.h;
  k.fx = k.fy = o.w / (2 * std::tan(o.fov_x_deg * M_PI / 360));
  k.cx = o.w / 2.0;
  k.cy = o.h / 2.0;
  const Vec3d target(0, 0.6, 0);
  for (int i = 0; i < o.scans; ++i) {
    const double a = 2 * M_PI * i / o.scans;
    const Vec3d eye(o.ring_radius * std::cos(a), o.height, o.ring_radius * std::sin(a));
    const Mat4d pose = synth::look_at(eye, o.plane_only ? Vec3d(eye.x() * 0.3, 0, eye.z() * 0.3) : target);
    TexelImage s;
    s.name = fmt::format("scan_{:03d}", i);
    s.color_intrinsics = k;
    s.color = ImageU8(o.w, o.h, 3, 0);
    s.noise.sigma0 = std::max(o.sigma0, 1e-4);
    s.noise.sigma1 = o.sigma1;
    ImageF depth(o.w, o.h, 1, 0.0f);
    for (int v = 0; v < o.h; ++v)
      for (int u = 0; u < o.w; ++u) {
        const double xn = (u + 0.5 - k.cx) / k.fx, yn = (v + 0.5 - k.cy) / k.fy;
        const Vec3d ds = Vec3d(xn, -yn, -1).normalized();
        const Vec3d d = pose.block<3, 3>(0, 0) * ds, e = pose.block<3, 1>(0, 3);
        double best = std::numeric_limits<double>::infinity();
        Vec3d n;
        auto take = [&](double t) {
          if (t > 0 && t < best) best = t;
        };
        if (o.plane_only) {
          if (d.y() < -1e-9) take(-e.y() / d.y());
        } else {
          take(detail::ray_box(e, d, Vec3d(-2.5, 0, -2), Vec3d(2.5, 3, 2), true, n));
          take(detail::ray_box(e, d, Vec3d(-0.7, 0, -0.4), Vec3d(-0.1, 0.8, 0.3), false, n));
          take(detail::ray_box(e, d, Vec3d(0.3, 0, -0.1), Vec3d(0.8, 0.45, 0.6), false, n));
          // A sphere (radius 0.3) at (0.1, 0.3, -0.9).
          const Vec3d c(0.1, 0.3, -0.9), oc = e - c;
          const double b = oc.dot(d), disc = b * b - (oc.squaredNorm() - 0.09);
          if (disc > 0) take(-b - std::sqrt(disc));
        }
        const double eps = normal(rng);
        if (!std::isfinite(best)) continue;
        const Vec3d p = e + best * d;
        const int cell = int(std::floor(p.x() * 4)) + int(std::floor(p.y() * 4)) + int(std::floor(p.z() * 4));
        const uint8_t g = (cell & 1) ? 200 : 60;
        for (int c = 0; c < 3; ++c) s.color.at(u, v, c) = static_cast<uint8_t>(g - 20 * c);
        const double r = best + eps * (o.sigma0 + o.sigma1 * best * best);
        depth.at(u, v) = static_cast<float>(o.depth_type == DepthType::Z ? r / std::sqrt(1 + xn * xn + yn * yn) : r);
      }
    fill_pinhole_scan(s, depth, o.depth_type, k);
    const bool perturb = o.pose_error_deg > 0 || o.pose_error_m > 0;
    s.world_from_color = perturb ? synth::perturb_pose(pose, o.pose_error_deg, o.pose_error_m, 1000 + o.seed * 97 + i) : pose;
    out.truth.push_back(pose);
    out.model.scans.push_back(std::move(s));
  }
  out.model.finalize();
  return out;
}

// Rotation (degrees) and translation (metres) between refined and true poses, both taken relative
// to scan `fixed` (the anchor of the refinement).
inline std::pair<double, double> relative_pose_error(const Mat4d& refined_fixed, const Mat4d& refined,
                                                     const Mat4d& true_fixed, const Mat4d& truth) {
  const Mat4d a = refined_fixed.inverse() * refined, b = true_fixed.inverse() * truth;
  const Mat4d d = b.inverse() * a;
  const double c = std::clamp((d.block<3, 3>(0, 0).trace() - 1) / 2, -1.0, 1.0);
  return {std::acos(c) * 180 / M_PI, d.block<3, 1>(0, 3).norm()};
}

}  // namespace texel::test
