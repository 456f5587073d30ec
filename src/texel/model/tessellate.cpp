#include "texel/model/tessellate.h"

#include <algorithm>
#include <limits>

#include "texel/model/free_space.h"
#include "texel/model/reliability.h"

namespace texel {

namespace {

// Neighbours closer than this are on the same surface (the start of the a_t ramp, rho < 3).
bool continuous(const TexelImage& s, const Vec3d& p, const Vec3d& q, double r) {
  const double sigma = s.noise.total(r, s.theta);
  return (p - q).norm() < 3 * sigma + 3 * std::sqrt(2.0) * r * s.theta;
}

}  // namespace

std::vector<Vec3f> estimate_normals(const TexelImage& s) {
  const int w = s.grid.w, h = s.grid.h;
  std::vector<Vec3d> pts(static_cast<size_t>(w) * h, Vec3d::Zero());
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      if (s.valid(u, v)) pts[s.index(u, v)] = s.point_sensor(u, v);

  auto tangent = [&](int u, int v, int du, int dv, Vec3d& t) {
    const size_t c = s.index(u, v);
    const double r = s.range[c];
    const Vec3d& p = pts[c];
    bool fwd = false, bwd = false;
    Vec3d pf, pb;
    const int uf = u + du, vf = v + dv, ub = u - du, vb = v - dv;
    if (uf < w && vf < h && s.valid(uf, vf) && continuous(s, p, pts[s.index(uf, vf)], r)) {
      fwd = true;
      pf = pts[s.index(uf, vf)];
    }
    if (ub >= 0 && vb >= 0 && s.valid(ub, vb) && continuous(s, p, pts[s.index(ub, vb)], r)) {
      bwd = true;
      pb = pts[s.index(ub, vb)];
    }
    if (fwd && bwd) t = pf - pb;
    else if (fwd) t = pf - p;
    else if (bwd) t = p - pb;
    else return false;
    return true;
  };

  std::vector<Vec3d> raw(pts.size(), Vec3d::Zero());
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      if (!s.valid(u, v)) continue;
      Vec3d tu, tv;
      if (!tangent(u, v, 1, 0, tu) || !tangent(u, v, 0, 1, tv)) continue;
      Vec3d n = tu.cross(tv);
      if (n.norm() < 1e-20) continue;
      n.normalize();
      if (n.dot(-pts[s.index(u, v)]) < 0) n = -n;  // towards the sensor: n.s > 0
      raw[s.index(u, v)] = n;
    }

  std::vector<Vec3f> out(pts.size(), Vec3f::Zero());
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const size_t c = s.index(u, v);
      if (!s.valid(u, v)) continue;
      Vec3d sum = Vec3d::Zero();
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const int uu = u + du, vv = v + dv;
          if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
          const size_t k = s.index(uu, vv);
          if (raw[k].isZero() || !continuous(s, pts[c], pts[k], s.range[c])) continue;
          sum += raw[k];
        }
      if (sum.norm() < 1e-12) {
        // An isolated sample: face the sensor.
        sum = -pts[c];
      }
      out[c] = sum.normalized().cast<float>();
    }
  return out;
}

double triangle_rho_of(const TexelImage& s, uint32_t a, uint32_t b, uint32_t c, const FreeSpace* free_space) {
  auto p = [&](uint32_t i) { return s.point_sensor(static_cast<int>(i % s.grid.w), static_cast<int>(i / s.grid.w)); };
  const Vec3d pa = p(a), pb = p(b), pc = p(c);
  const double longest = std::max({(pa - pb).norm(), (pb - pc).norm(), (pc - pa).norm()});
  const double rbar = (s.range[a] + s.range[b] + s.range[c]) / 3.0;
  const double rho = triangle_rho(longest, rbar, s.theta, s.noise.total(rbar, s.theta));
  if (free_space && rho > kFreeSpaceRho && rho < kRhoDrop) {
    const Vec3d centre = (s.world_from_sensor() * ((pa + pb + pc) / 3).homogeneous()).head<3>();
    if (free_space->seen_through(s, centre)) return kRhoDrop;
  }
  return rho;
}

ScanMesh tessellate(const TexelImage& s, const FreeSpace* free_space) {
  ScanMesh m;
  const int w = s.grid.w, h = s.grid.h;
  const Mat4d wfs = s.world_from_sensor();
  const Mat3d rot = wfs.block<3, 3>(0, 0);
  const auto normals = estimate_normals(s);
  m.positions.resize(static_cast<size_t>(w) * h, Vec3f::Zero());
  m.normals.resize(m.positions.size(), Vec3f::Zero());
  m.texcoords.resize(m.positions.size(), Eigen::Vector2f::Zero());
  const double cw = std::max(1, s.color.w), ch = std::max(1, s.color.h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      if (!s.valid(u, v)) continue;
      const size_t i = s.index(u, v);
      const Vec3d ps = s.point_sensor(u, v);
      m.positions[i] = (wfs * ps.homogeneous()).head<3>().cast<float>();
      m.normals[i] = (rot * normals[i].cast<double>()).cast<float>();
      if (auto px = s.color_pixel(ps)) m.texcoords[i] = Eigen::Vector2f(px->x() / cw, px->y() / ch);
    }
  m.rejected = surviving_triangles(s, m.indices, m.triangle_reliability, free_space);
  return m;
}

size_t surviving_triangles(const TexelImage& s, std::vector<uint32_t>& indices, std::vector<float>& a_t,
                           const FreeSpace* free_space) {
  const int w = s.grid.w, h = s.grid.h;
  size_t rejected = 0;
  auto emit = [&](uint32_t a, uint32_t b, uint32_t c) {
    const double rho = triangle_rho_of(s, a, b, c, free_space);
    if (!(rho < kRhoDrop)) {
      ++rejected;
      return;
    }
    indices.insert(indices.end(), {a, b, c});
    a_t.push_back(static_cast<float>(triangle_reliability(rho)));
  };
  for (int v = 0; v + 1 < h; ++v)
    for (int u = 0; u + 1 < w; ++u) {
      const uint32_t i00 = static_cast<uint32_t>(s.index(u, v)), i10 = static_cast<uint32_t>(s.index(u + 1, v));
      const uint32_t i01 = static_cast<uint32_t>(s.index(u, v + 1)), i11 = static_cast<uint32_t>(s.index(u + 1, v + 1));
      const bool v00 = s.valid(u, v), v10 = s.valid(u + 1, v), v01 = s.valid(u, v + 1), v11 = s.valid(u + 1, v + 1);
      if (v00 && v01 && v10) emit(i00, i01, i10);
      if (v10 && v01 && v11) emit(i10, i01, i11);
    }
  return rejected;
}

std::vector<uint8_t> coloured_samples(const TexelImage& s) {
  const Intrinsics& k = s.color_intrinsics;
  const double fold = k.distortion.any() ? k.distortion.fold_radius() : std::numeric_limits<double>::infinity();
  std::vector<uint8_t> out(s.range.size(), 0);
  for (int v = 0; v < s.grid.h; ++v)
    for (int u = 0; u < s.grid.w; ++u) {
      if (!s.valid(u, v)) continue;
      const Vec3d pc = (s.color_from_depth * s.point_sensor(u, v).homogeneous()).head<3>();
      if (!(-pc.z() > 1e-12) || !(Vec2d(pc.x(), pc.y()).norm() < fold * -pc.z())) continue;
      const std::optional<Vec2d> px = k.project(pc);
      out[s.index(u, v)] = px && px->x() >= 0 && px->x() <= k.w && px->y() >= 0 && px->y() <= k.h;
    }
  return out;
}

}  // namespace texel
