// Colour helpers of the render output and the view's projection (view_math.h, scan_select.h
// depth_range).
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "texel/core/srgb.h"
#include "texel/render/scan_select.h"
#include "texel/render/view_math.h"

using namespace texel;

// JPEG and BMP keep no alpha: the render is composited over the background in linear light, so a
// half-covered edge pixel is half foreground, half background, as the viewer's window shows it.
TEST(ViewMath, OverBackgroundBlendsEdgesInLinearLight) {
  ImageU8 rgba(3, 1, 4, 0);
  const uint8_t px[3][4] = {{200, 40, 40, 255}, {9, 9, 9, 0}, {255, 255, 255, 128}};
  for (int i = 0; i < 3; ++i)
    for (int c = 0; c < 4; ++c) rgba.data[size_t(4 * i + c)] = px[i][c];
  const Eigen::Vector3f red(1, 0, 0);
  const ImageU8 out = render::over_background(rgba, red);
  ASSERT_EQ(out.c, 3);
  EXPECT_EQ(out.data[0], 200);  // opaque: as rendered
  EXPECT_EQ(out.data[1], 40);
  EXPECT_EQ(out.data[3], 255);  // uncovered: the background
  EXPECT_EQ(out.data[4], 0);
  const float a = 128.0f / 255.0f;
  EXPECT_EQ(out.data[6], 255);                       // white over red, red channel
  EXPECT_EQ(out.data[7], linear_to_srgb8(a * 1.0f));  // white over red, green: a in linear light
  EXPECT_GT(out.data[7], 128);                       // brighter than an sRGB-space blend
}

// Reverse z: depth 1 at the near plane, 0 at the far one, near / t without one; the pixel grid as
// DESIGN.md §3 (centre (u + 0.5, v + 0.5)).
TEST(ViewMath, ReverseZMapsTheNearPlaneToOneAndTheFarToZero) {
  Intrinsics k;
  k.w = 200, k.h = 100, k.fx = 80, k.fy = 90, k.cx = 100, k.cy = 50;
  auto depth = [](const Mat4d& m, double t) {
    const Eigen::Vector4d c = m * Eigen::Vector4d(0.3 * t, -0.1 * t, -t, 1);
    return c.z() / c.w();
  };
  for (const auto& [n, f] : {std::pair{1e-3, 10.0}, std::pair{3e4, 3e4 + 6}}) {
    const Mat4d m = render::clip_from_camera(k, n, f);
    EXPECT_NEAR(depth(m, n), 1, 1e-9) << n;
    EXPECT_NEAR(depth(m, f), 0, 1e-9) << n;
    EXPECT_LT(depth(m, 0.5 * (n + f)), depth(m, 0.4 * (n + f) + 0.2 * n)) << n;  // nearer is larger
  }
  const Mat4d inf = render::clip_from_camera(k, 0.01);
  EXPECT_NEAR(depth(inf, 5), 0.01 / 5, 1e-15);
  // A point on pixel (u, v)'s centre ray lands there: x_ndc = 2 (u + 0.5) / W - 1, row 0 at the top.
  const Eigen::Vector4d c = render::clip_from_camera(k, 0.1, 100) *
                            Eigen::Vector4d((150.5 - k.cx) / k.fx * 2, -(20.5 - k.cy) / k.fy * 2, -2, 1);
  EXPECT_NEAR((c.x() / c.w() + 1) / 2 * k.w, 150.5, 1e-9);
  EXPECT_NEAR((1 - c.y() / c.w()) / 2 * k.h, 20.5, 1e-9);
}

// The depth planes hug the drawn scans' boxes: from 100 km they lie within the model's size of
// it; from inside, the near plane is the model's (1 mm); a box behind the eye or no box at all
// still gives near < far; a scan left out does not widen them.
TEST(DepthRange, HugsTheBoxesOfTheScansDrawn) {
  render::ScanBounds a, b;
  a.empty = false, a.box_min = Vec3d(-1, -1, -1), a.box_max = Vec3d(1, 1, 1);
  b.empty = false, b.box_min = Vec3d(-1, -1, -50), b.box_max = Vec3d(1, 1, -40);
  auto at = [](const Vec3d& eye) {
    Mat4d pose = Mat4d::Identity();  // looking along -z
    pose.block<3, 1>(0, 3) = eye;
    return pose;
  };
  const render::DepthRange far = render::depth_range({a}, at(Vec3d(0, 0, 1e5)));
  EXPECT_LT(far.near, 1e5 - 1);
  EXPECT_GT(far.near, 1e5 - 2);
  EXPECT_GT(far.far, 1e5 + 1);
  EXPECT_LT(far.far, 1e5 + 2);
  const render::DepthRange inside = render::depth_range({a}, at(Vec3d(0, 0, 0.5)));
  EXPECT_EQ(inside.near, render::near_plane({a}));
  EXPECT_GT(inside.far, 1.5);
  const render::DepthRange behind = render::depth_range({a}, at(Vec3d(0, 0, -10)));
  EXPECT_GT(behind.far, behind.near);
  const render::DepthRange none = render::depth_range({}, at(Vec3d(0, 0, 0)));
  EXPECT_TRUE(std::isfinite(none.far));
  EXPECT_GT(none.far, none.near);
  const render::DepthRange both = render::depth_range({a, b}, at(Vec3d(0, 0, 10)));
  EXPECT_GT(both.far, 60);
  const render::DepthRange left_out = render::depth_range({a, b}, at(Vec3d(0, 0, 10)), {1});
  const render::DepthRange alone = render::depth_range({a}, at(Vec3d(0, 0, 10)));
  EXPECT_EQ(left_out.near, alone.near);
  EXPECT_EQ(left_out.far, alone.far);
  EXPECT_LT(alone.far, 12);
}
