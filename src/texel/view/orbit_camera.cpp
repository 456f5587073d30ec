#include "texel/view/orbit_camera.h"

#include <algorithm>
#include <cmath>

namespace texel::view {

namespace {
Mat3d rotation(const Vec3d& axis, double angle) { return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(); }
}  // namespace

OrbitCamera::OrbitCamera(const Vec3d& up) : up_(up.normalized()) {}

double OrbitCamera::pivot_distance() const { return (pivot_ - pose_.block<3, 1>(0, 3)).norm(); }

void OrbitCamera::set_pose(const Mat4d& world_from_camera, double pivot_distance) {
  pose_ = world_from_camera;
  const Vec3d forward = -pose_.block<3, 1>(0, 2);
  pivot_ = pose_.block<3, 1>(0, 3) + forward * std::max(pivot_distance, 1e-6);
}

void OrbitCamera::frame(const Aabb& bounds, double vfov) {
  if (bounds.empty()) return;
  const double radius = std::max(0.5 * bounds.size().norm(), 1e-6);
  const double dist = radius / std::sin(std::clamp(vfov, 0.1, 3.0) / 2);
  const Vec3d forward = -pose_.block<3, 1>(0, 2);
  pivot_ = bounds.center();
  pose_.block<3, 1>(0, 3) = pivot_ - forward * dist;
}

void OrbitCamera::orbit(double dx, double dy) {
  const Vec3d right = pose_.block<3, 1>(0, 0);
  // Keep the pitch away from the poles so the camera never flips over the up axis.
  const Vec3d forward = -pose_.block<3, 1>(0, 2);
  const double elev = std::asin(std::clamp(forward.dot(up_), -1.0, 1.0));
  const double limit = 85 * M_PI / 180;
  const double pitch = std::clamp(elev - dy, -limit, limit) - elev;
  const Mat3d r = rotation(up_, -dx) * rotation(right, pitch);  // +angle about right raises forward
  Mat4d t = Mat4d::Identity();
  t.block<3, 3>(0, 0) = r;
  t.block<3, 1>(0, 3) = pivot_ - r * pivot_;
  pose_ = t * pose_;
}

void OrbitCamera::pan(double dx, double dy) {
  const double d = pivot_distance();
  const Vec3d shift = pose_.block<3, 1>(0, 0) * (-dx * d) + pose_.block<3, 1>(0, 1) * (dy * d);
  pose_.block<3, 1>(0, 3) += shift;
  pivot_ += shift;
}

void OrbitCamera::zoom(double steps) {
  // The distance is clamped: 0.9^10000 is 0, and a camera left on its pivot could not zoom out again.
  const double d = std::clamp(pivot_distance() * std::pow(0.9, steps), kMinPivotDistance, kMaxPivotDistance);
  pose_.block<3, 1>(0, 3) = pivot_ + pose_.block<3, 1>(0, 2) * d;  // the pivot lies along -z
}

void OrbitCamera::fly(const Vec3d& move) {
  const Vec3d world = pose_.block<3, 3>(0, 0) * move;
  pose_.block<3, 1>(0, 3) += world;
  pivot_ += world;
}

void OrbitCamera::look(double dx, double dy) {
  const double d = pivot_distance();
  const Vec3d eye = pose_.block<3, 1>(0, 3);
  const Vec3d right = pose_.block<3, 1>(0, 0);
  const Mat3d r = rotation(up_, -dx) * rotation(right, -dy);
  pose_.block<3, 3>(0, 0) = r * pose_.block<3, 3>(0, 0);
  pivot_ = eye - pose_.block<3, 1>(0, 2) * d;
}

Vec3d estimate_up(const TexelModel& model) {
  Vec3d sum = Vec3d::Zero();
  for (const auto& s : model.scans) sum += s.world_from_color.block<3, 1>(0, 1);
  return sum.norm() > 1e-9 ? Vec3d(sum.normalized()) : Vec3d::UnitY();
}

}  // namespace texel::view
