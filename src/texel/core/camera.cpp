#include "texel/core/camera.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace texel {

Vec2d Distortion::apply(const Vec2d& xy) const {
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * (k3 + r2 * k4)));
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

double Distortion::fold_radius() const {
  auto slope = [&](double r) {
    const double r2 = r * r;
    return 1 + r2 * (3 * k1 + r2 * (5 * k2 + r2 * (7 * k3 + r2 * 9 * k4)));
  };
  constexpr double kStep = 1e-3, kMax = 10;
  double lo = 0;
  for (double r = kStep; r <= kMax; r += kStep) {
    if (!(slope(r) > 0)) {
      double hi = r;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (slope(mid) > 0 ? lo : hi) = mid;
      }
      return lo;
    }
    lo = r;
  }
  return std::numeric_limits<double>::infinity();
}

std::optional<Vec2d> Distortion::undistort(const Vec2d& xd) const { return undistort(xd, fold_radius()); }

std::optional<Vec2d> Distortion::undistort(const Vec2d& xd, double fold) const {
  if (!any()) return xd;
  if (!xd.allFinite() || !(fold > 0)) return std::nullopt;
  // Analytic Jacobian of apply at x.
  auto jacobian = [&](const Vec2d& x) {
    const double u = x.x(), v = x.y(), r2 = u * u + v * v;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * (k3 + r2 * k4)));
    const double dradial = k1 + r2 * (2 * k2 + r2 * (3 * k3 + r2 * 4 * k4));  // d radial / d r2
    Eigen::Matrix2d j;
    j(0, 0) = radial + 2 * u * u * dradial + 2 * p1 * v + 6 * p2 * u;
    j(0, 1) = 2 * u * v * dradial + 2 * p1 * u + 2 * p2 * v;
    j(1, 0) = 2 * u * v * dradial + 2 * p1 * u + 2 * p2 * v;
    j(1, 1) = radial + 2 * v * v * dradial + 6 * p1 * v + 2 * p2 * u;
    return j;
  };
  // Start inside the fold (a lens that magnifies first may put xd beyond it).
  Vec2d x = xd.norm() < fold ? xd : Vec2d(xd * (0.9 * fold / xd.norm()));
  for (int it = 0; it < 40; ++it) {
    const Vec2d f = apply(x) - xd;
    const Eigen::Matrix2d j = jacobian(x);
    const double det = j.determinant();
    if (!(det > 1e-9)) return std::nullopt;  // folded or singular: no inverse on this branch
    if (f.norm() < 1e-12 * (1 + xd.norm()) && x.norm() < fold) return x;
    Vec2d step = j.inverse() * f;
    // Damped: a full step may jump past the fold onto an outer branch, which solves apply too;
    // shorten it until the residual falls inside the fold radius.
    double t = 1;
    auto better = [&](double tt) {
      const Vec2d y = x - tt * step;
      return y.norm() < fold && (apply(y) - xd).norm() < f.norm();
    };
    for (int k = 0; k < 30 && !better(t); ++k) t *= 0.5;
    if (!better(t)) return std::nullopt;
    x -= t * step;
    if (!x.allFinite()) return std::nullopt;
  }
  if (x.norm() < fold && (apply(x) - xd).norm() < 1e-9 * (1 + xd.norm()) && jacobian(x).determinant() > 1e-9) return x;
  return std::nullopt;
}

std::string implausible_intrinsics(const Intrinsics& k) {
  constexpr double kMinFocal = 1e-3, kMaxFocal = 1e5, kMaxOutside = 100;
  char buf[256];
  const struct {
    const char* f;
    const char* c;
    double fv, cv;
    int size;
  } axes[2] = {{"fl_x", "cx", k.fx, k.cx, k.w}, {"fl_y", "cy", k.fy, k.cy, k.h}};
  for (const auto& a : axes) {
    if (a.size <= 0) continue;
    const double n = a.size;
    if (!std::isfinite(a.fv) || !(a.fv >= kMinFocal * n && a.fv <= kMaxFocal * n)) {
      std::snprintf(buf, sizeof buf, "focal length %s %g is implausible for an image %d pixels across (expected %g..%g)", a.f,
                    a.fv, a.size, kMinFocal * n, kMaxFocal * n);
      return buf;
    }
    if (!std::isfinite(a.cv) || !(a.cv >= -kMaxOutside * n && a.cv <= (kMaxOutside + 1) * n)) {
      std::snprintf(buf, sizeof buf, "principal point %s %g is far outside the image (%d pixels across; expected %g..%g)", a.c,
                    a.cv, a.size, -kMaxOutside * n, (kMaxOutside + 1) * n);
      return buf;
    }
  }
  return "";
}

Intrinsics Intrinsics::scaled_to(int new_w, int new_h) const {
  Intrinsics k = *this;
  const double sx = static_cast<double>(new_w) / w, sy = static_cast<double>(new_h) / h;
  k.fx *= sx;
  k.cx *= sx;
  k.fy *= sy;
  k.cy *= sy;
  k.w = new_w;
  k.h = new_h;
  return k;
}

Intrinsics Intrinsics::resized_keep_vfov(int new_w, int new_h) const {
  Intrinsics k = *this;
  const double s = static_cast<double>(new_h) / h;
  k.fx = fx * s;
  k.fy = fy * s;
  k.cx = cx * s + (new_w - w * s) / 2.0;
  k.cy = cy * s;
  k.w = new_w;
  k.h = new_h;
  return k;
}

std::optional<Vec2d> Intrinsics::border_pixel_without_ray() const {
  if (!distortion.any()) return std::nullopt;
  const double fold = distortion.fold_radius();
  for (int i = 0; i <= 64; ++i)
    for (const Vec2d& px : {Vec2d(w * i / 64.0, 0), Vec2d(w * i / 64.0, h), Vec2d(0, h * i / 64.0), Vec2d(w, h * i / 64.0)})
      if (!distortion.undistort(Vec2d((px.x() - cx) / fx, (px.y() - cy) / fy), fold)) return px;
  return std::nullopt;
}

Vec3d Intrinsics::ray(double pu, double pv) const {
  return {(pu - cx) / fx, -(pv - cy) / fy, -1.0};
}

std::optional<Vec2d> Intrinsics::project(const Vec3d& p) const {
  const double depth = -p.z();
  if (!(depth > 1e-12)) return std::nullopt;
  Vec2d xy(p.x() / depth, -p.y() / depth);
  if (distortion.any()) xy = distortion.apply(xy);
  return Vec2d(fx * xy.x() + cx, fy * xy.y() + cy);
}

const char* to_string(DepthModel m) {
  switch (m) {
    case DepthModel::Pinhole: return "pinhole";
    case DepthModel::Spherical: return "spherical";
    case DepthModel::Xyz: return "xyz";
  }
  return "?";
}

const char* to_string(DepthType t) { return t == DepthType::Z ? "z" : "range"; }

std::optional<Vec2d> DepthGrid::position(const Vec3d& p) const {
  if (model == DepthModel::Pinhole) {  // unit_ray's inverse: no distortion, as Intrinsics::ray
    if (!(-p.z() > 1e-12)) return std::nullopt;
    return Vec2d(pinhole.fx * p.x() / -p.z() + pinhole.cx, pinhole.fy * -p.y() / -p.z() + pinhole.cy);
  }
  if (model != DepthModel::Spherical) return std::nullopt;
  const double r = p.norm();
  if (!(r > 0)) return std::nullopt;
  const double el = std::asin(std::clamp(p.y() / r, -1.0, 1.0)), az = std::atan2(p.x(), -p.z());
  const Vec2d uv((az - sphere.az_min) / (sphere.az_max - sphere.az_min) * w,
                 (sphere.el_max - el) / (sphere.el_max - sphere.el_min) * h);
  if (!uv.allFinite()) return std::nullopt;
  return uv;
}

Vec3d DepthGrid::unit_ray_at(double pu, double pv) const {
  if (model == DepthModel::Spherical) {
    const double az = sphere.az_min + pu * (sphere.az_max - sphere.az_min) / w;
    const double el = sphere.el_max - pv * (sphere.el_max - sphere.el_min) / h;
    return {std::sin(az) * std::cos(el), std::sin(el), -std::cos(az) * std::cos(el)};
  }
  return pinhole.ray(pu, pv).normalized();
}

double DepthGrid::angular_pitch() const {
  if (model == DepthModel::Spherical) return (sphere.el_max - sphere.el_min) / h;
  return 1.0 / pinhole.fy;
}

double z_to_range(const Intrinsics& k, int u, int v, double z) {
  const double xn = (u + 0.5 - k.cx) / k.fx, yn = (v + 0.5 - k.cy) / k.fy;
  return z * std::sqrt(1 + xn * xn + yn * yn);
}

double range_to_z(const Intrinsics& k, int u, int v, double range) {
  const double xn = (u + 0.5 - k.cx) / k.fx, yn = (v + 0.5 - k.cy) / k.fy;
  return range / std::sqrt(1 + xn * xn + yn * yn);
}

Vec3d backproject_pinhole(const Intrinsics& k, int u, int v, double d, DepthType type) {
  const double z = type == DepthType::Z ? d : range_to_z(k, u, v, d);
  const double xn = (u + 0.5 - k.cx) / k.fx, yn = (v + 0.5 - k.cy) / k.fy;
  return {xn * z, -yn * z, -z};
}

bool is_rigid(const Mat4d& m, double tol) {
  if (!m.allFinite()) return false;
  if (std::abs(m(3, 0)) > tol || std::abs(m(3, 1)) > tol || std::abs(m(3, 2)) > tol ||
      std::abs(m(3, 3) - 1) > tol)
    return false;
  const Mat3d r = m.block<3, 3>(0, 0);
  if ((r * r.transpose() - Mat3d::Identity()).cwiseAbs().maxCoeff() > tol) return false;
  return r.determinant() > 0;
}

}  // namespace texel

namespace texel {
Mat4d clip_from_camera(const Intrinsics& k, double n, double f) {
  // x_ndc = 2 (fx x / -z + cx) / W - 1 and y_ndc = 1 - 2 (fy (-y) / -z + cy) / H, with w_clip = -z.
  Mat4d m = Mat4d::Zero();
  m(0, 0) = 2 * k.fx / k.w;
  m(0, 2) = 1 - 2 * k.cx / k.w;
  m(1, 1) = 2 * k.fy / k.h;
  m(1, 2) = -(1 - 2 * k.cy / k.h);
  m(2, 2) = -(f + n) / (f - n);
  m(2, 3) = -2 * f * n / (f - n);
  m(3, 2) = -1;
  return m;
}
}  // namespace texel
