#pragma once
// Camera models and the one place where range samples are back-projected, z and range are
// converted, and points are projected into the colour image (DESIGN.md §3, FORMAT.md).
// Pixel (u, v) has its centre at (u + 0.5, v + 0.5); camera axes are OpenGL (x right, y up,
// looking along -z).
#include <array>
#include <optional>
#include <string>

#include "texel/core/types.h"

namespace texel {

// OpenCV distortion of normalised coordinates (x right, y down): radial k1..k4 (r^2..r^8),
// tangential p1, p2.
struct Distortion {
  double k1 = 0, k2 = 0, k3 = 0, k4 = 0, p1 = 0, p2 = 0;
  bool any() const { return k1 != 0 || k2 != 0 || k3 != 0 || k4 != 0 || p1 != 0 || p2 != 0; }
  Vec2d apply(const Vec2d& xy) const;
  // The radius where the radial part folds (d(r (1 + k1 r^2 + ... + k4 r^8))/dr first reaches 0), or
  // infinity (none within r = 10, 84 degrees off axis).
  double fold_radius() const;
  // apply's inverse by damped Newton iterations kept inside the fold radius: the undistorted point
  // on the lens's invertible branch (inside the fold, apply's Jacobian keeping orientation), or
  // nullopt where there is none (beyond the fold of a strong barrel distortion) or it does not
  // converge. The second form takes fold_radius() computed once (it scans the polynomial).
  std::optional<Vec2d> undistort(const Vec2d& xy_distorted) const;
  std::optional<Vec2d> undistort(const Vec2d& xy_distorted, double fold) const;
  bool operator==(const Distortion&) const = default;
};

// Pinhole intrinsics in pixels.
struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int w = 0, h = 0;
  Distortion distortion;
  bool operator==(const Intrinsics&) const = default;

  // Scales to another image size (co-axial rescale, FORMAT.md): fx' = fx sx, cx' = cx sx.
  Intrinsics scaled_to(int new_w, int new_h) const;
  // Rendering at W x H keeps the vertical field of view (DESIGN.md §3).
  Intrinsics resized_keep_vfov(int new_w, int new_h) const;
  // Camera-axis ray (x_n, -y_n, -1) through the pixel position (pu, pv) (pixel centre: u + 0.5).
  Vec3d ray(double pu, double pv) const;
  // Projects a point in camera axes to a continuous pixel position (texture coordinate * size),
  // applying distortion. nullopt when the point is behind the camera.
  std::optional<Vec2d> project(const Vec3d& p_cam) const;
  // A pixel of the image's border that the lens has no ray through (it folds inside the image:
  // a strong barrel distortion), or nullopt; the border is where a fold shows first.
  std::optional<Vec2d> border_pixel_without_ray() const;
};

// Why a pinhole camera's intrinsics are absurd (a typo, a unit mix-up), or "" when they are
// plausible. Deliberately wide, so real wide and narrow lenses pass: each focal length must be
// finite and within [1e-3, 1e5] times the image size along its axis (fields of view from about
// 179.9 degrees down to about 0.0006 degrees), and the principal point within 100 image sizes of
// the image.
std::string implausible_intrinsics(const Intrinsics& k);

enum class DepthModel { Pinhole, Spherical, Xyz };
enum class DepthType { Z, Range };

const char* to_string(DepthModel m);
const char* to_string(DepthType t);

// Angular extent of a spherical (scanning lidar) grid, radians.
struct SphericalGrid {
  double az_min = 0, az_max = 0, el_min = 0, el_max = 0;
};

// The geometry of a range grid: how sample (u, v) maps to a ray in the depth sensor's frame.
struct DepthGrid {
  DepthModel model = DepthModel::Pinhole;
  int w = 0, h = 0;
  Intrinsics pinhole;      // DepthModel::Pinhole
  SphericalGrid sphere;    // DepthModel::Spherical

  // Unit ray direction of sample (u, v), pinhole and spherical models.
  Vec3d unit_ray(int u, int v) const { return unit_ray_at(u + 0.5, v + 0.5); }
  // The same at a continuous grid position (sample centres at u + 0.5, v + 0.5).
  Vec3d unit_ray_at(double pu, double pv) const;
  // Its inverse: the continuous grid position (u + 0.5, v + 0.5 at sample centres) of a point in
  // sensor axes; nullopt behind a pinhole sensor, at the origin, or for an xyz grid.
  std::optional<Vec2d> position(const Vec3d& p_sensor) const;
  // Angular pitch theta_i (DESIGN.md §3); for xyz grids it is measured, see TexelImage.
  double angular_pitch() const;
};

// z <-> range along the pinhole ray through (u, v): z = d / sqrt(1 + x_n^2 + y_n^2).
double z_to_range(const Intrinsics& k, int u, int v, double z);
double range_to_z(const Intrinsics& k, int u, int v, double range);

// Back-projection of a pinhole sample with value d (z-depth or range) into sensor axes:
// P = (x_n z, -y_n z, -z).
Vec3d backproject_pinhole(const Intrinsics& k, int u, int v, double d, DepthType type);

// "No return": 0, negative or non-finite (65535 is handled by the 16-bit decoder).
inline bool is_return(float r) { return r > 0.0f && r < std::numeric_limits<float>::infinity(); }

// Rigid check: finite, orthonormal rotation with det +1, last row (0, 0, 0, 1).
bool is_rigid(const Mat4d& m, double tol = 1e-4);

}  // namespace texel

namespace texel {
// OpenGL clip-from-camera matrix of a pinhole view (pixel centres at u + 0.5, v down in the image,
// OpenGL camera axes), with depth range [near, far]. Distortion is not representable and ignored.
Mat4d clip_from_camera(const Intrinsics& k, double near, double far);
}  // namespace texel
