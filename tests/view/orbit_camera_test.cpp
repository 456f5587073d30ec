// The viewer's camera math.
#include <gtest/gtest.h>

#include "texel/view/orbit_camera.h"

using namespace texel;
using view::OrbitCamera;

TEST(OrbitCamera, OrbitKeepsDistanceToPivotAndLooksAtIt) {
  OrbitCamera cam;
  Mat4d pose = Mat4d::Identity();
  pose(2, 3) = 3;  // at z = 3 looking down -z at the origin
  cam.set_pose(pose, 3);
  cam.orbit(0.7, 0.3);
  EXPECT_NEAR(cam.pivot_distance(), 3, 1e-9);
  const Vec3d forward = -cam.world_from_camera().block<3, 1>(0, 2);
  const Vec3d to_pivot = (cam.pivot() - cam.world_from_camera().block<3, 1>(0, 3)).normalized();
  EXPECT_NEAR(forward.dot(to_pivot), 1, 1e-9);
  EXPECT_GT(std::abs(cam.world_from_camera()(0, 3)), 0.5);  // it moved sideways
}

TEST(OrbitCamera, PitchIsClampedBeforeThePole) {
  OrbitCamera cam;
  Mat4d pose = Mat4d::Identity();
  pose(2, 3) = 3;
  cam.set_pose(pose, 3);
  for (int i = 0; i < 50; ++i) cam.orbit(0, 0.2);
  const Vec3d forward = -cam.world_from_camera().block<3, 1>(0, 2);
  EXPECT_LT(std::abs(forward.y()), std::sin(86 * M_PI / 180));
  EXPECT_GT(cam.world_from_camera()(1, 1), 0);  // still upright
}

TEST(OrbitCamera, ZoomPanFlyFrame) {
  OrbitCamera cam;
  Mat4d pose = Mat4d::Identity();
  pose(2, 3) = 10;
  cam.set_pose(pose, 10);
  cam.zoom(1);
  EXPECT_NEAR(cam.pivot_distance(), 9, 1e-9);
  cam.pan(0.1, 0);
  EXPECT_NEAR(cam.pivot().x(), -0.9, 1e-9);  // dragging right moves the scene right: camera goes left
  cam.fly(Vec3d(0, 0, -1));
  EXPECT_NEAR(cam.world_from_camera()(2, 3), 8, 1e-9);
  Aabb b;
  b.add(Vec3d(-1, -1, -1));
  b.add(Vec3d(1, 1, 1));
  cam.frame(b, 1.0);
  EXPECT_NEAR(cam.pivot().norm(), 0, 1e-9);
  EXPECT_NEAR(cam.pivot_distance(), std::sqrt(3.0) / std::sin(0.5), 1e-9);
}

// A huge zoom stops at the limits and comes back: 0.9^10000 is 0, which left the camera on its
// pivot (a blank view) that no zoom could leave.
TEST(OrbitCamera, ZoomIsClampedAndReversible) {
  OrbitCamera cam;
  Mat4d pose = Mat4d::Identity();
  pose(2, 3) = 10;
  cam.set_pose(pose, 10);
  cam.zoom(10000);
  EXPECT_NEAR(cam.pivot_distance(), OrbitCamera::kMinPivotDistance, 1e-12);
  cam.zoom(-10000);
  EXPECT_NEAR(cam.pivot_distance(), OrbitCamera::kMaxPivotDistance, 1e-3);
  cam.zoom(-1e6);
  EXPECT_TRUE(cam.world_from_camera().allFinite());
  cam.zoom(std::log(OrbitCamera::kMaxPivotDistance / 10) / std::log(1 / 0.9));
  EXPECT_NEAR(cam.pivot_distance(), 10, 1e-6);
  EXPECT_NEAR(cam.world_from_camera()(2, 3), 10, 1e-6);  // still along its axis
}

TEST(OrbitCamera, LookRotatesAboutTheEye) {
  OrbitCamera cam;
  cam.set_pose(Mat4d::Identity(), 2);
  cam.look(0.3, 0);
  const Vec3d eye = cam.world_from_camera().block<3, 1>(0, 3);
  EXPECT_NEAR(eye.norm(), 0, 1e-12);
  EXPECT_NEAR(cam.pivot_distance(), 2, 1e-9);
}

TEST(OrbitCamera, UpFromScans) {
  TexelModel m;
  TexelImage s;
  s.world_from_color = Mat4d::Identity();
  s.world_from_color.block<3, 3>(0, 0) = Eigen::AngleAxisd(M_PI, Vec3d::UnitX()).toRotationMatrix();  // y down
  m.scans.push_back(s);
  EXPECT_NEAR(view::estimate_up(m).y(), -1, 1e-12);
}
