#pragma once
// The viewer's camera: orbit around a pivot, pan, zoom, fly with mouse look, frame-all and jumps
// to any view. Pure math (no GL), so tests can drive it.
#include "texel/model/texel_image.h"

namespace texel::view {

class OrbitCamera {
 public:
  // `up`: the world's up direction (e.g. the mean of the scans' camera y axes).
  OrbitCamera(const Vec3d& up = Vec3d::UnitY());

  // Sets the camera to a view; the pivot is placed `pivot_distance` in front of it.
  void set_pose(const Mat4d& world_from_camera, double pivot_distance);
  // Looks at the bounds from the current direction, far enough to see all of it with vertical fov.
  void frame(const Aabb& bounds, double vfov);

  void orbit(double dx_rad, double dy_rad);   // yaw about `up` through the pivot, pitch about the camera's x
  void pan(double dx, double dy);             // in units of the pivot distance
  void zoom(double steps);                    // > 0 moves towards the pivot (10 % per step), within the limits
  static constexpr double kMinPivotDistance = 1e-6, kMaxPivotDistance = 1e9;  // metres
  void fly(const Vec3d& move_camera_axes);    // metres along camera x (right), y (up), -z (forward = -z)
  void look(double dx_rad, double dy_rad);    // rotate the camera about its own position (mouse look)

  const Mat4d& world_from_camera() const { return pose_; }
  const Vec3d& pivot() const { return pivot_; }
  double pivot_distance() const;

 private:
  Mat4d pose_ = Mat4d::Identity();
  Vec3d pivot_ = Vec3d(0, 0, -1);
  Vec3d up_;
};

// The world's up direction from a model's scans: the normalised mean of their camera y axes.
Vec3d estimate_up(const TexelModel& model);

}  // namespace texel::view
