#pragma once
// Small math types used across texel (Eigen, double precision on the CPU).
#include <algorithm>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace texel {
using Vec2d = Eigen::Vector2d;
using Vec3d = Eigen::Vector3d;
using Vec4d = Eigen::Vector4d;
using Vec3f = Eigen::Vector3f;
using Mat3d = Eigen::Matrix3d;
using Mat4d = Eigen::Matrix4d;
using Mat4f = Eigen::Matrix4f;

// Axis-aligned bounding box; empty until a point is added.
struct Aabb {
  Vec3d lo = Vec3d::Constant(std::numeric_limits<double>::infinity());
  Vec3d hi = Vec3d::Constant(-std::numeric_limits<double>::infinity());
  bool empty() const { return lo.x() > hi.x(); }
  void add(const Vec3d& p) { lo = lo.cwiseMin(p); hi = hi.cwiseMax(p); }
  void add(const Aabb& b) { if (!b.empty()) { add(b.lo); add(b.hi); } }
  Vec3d center() const { return 0.5 * (lo + hi); }
  Vec3d size() const { return empty() ? Vec3d::Zero() : Vec3d(hi - lo); }
  // The largest |coordinate| of the box (how far from the origin it reaches); 0 when empty.
  double reach() const { return empty() ? 0.0 : std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff()); }
};

// OpenCV camera axes (x right, y down, z forward) <-> OpenGL axes (x right, y up, -z forward).
inline Mat4d opencv_to_opengl() {
  Mat4d m = Mat4d::Identity();
  m(1, 1) = -1.0;
  m(2, 2) = -1.0;
  return m;
}
}  // namespace texel
