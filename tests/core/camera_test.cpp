// Back-projection, z <-> range and colour projection on analytic cases.
#include <gtest/gtest.h>

#include "support/test_support.h"
#include "texel/core/camera.h"
#include "texel/model/texel_image.h"

using namespace texel;

namespace {
Intrinsics test_k() {
  Intrinsics k;
  k.fx = 500;
  k.fy = 480;
  k.cx = 320;
  k.cy = 240;
  k.w = 640;
  k.h = 480;
  return k;
}
}  // namespace

TEST(Camera, PlaneAtKnownDistanceBackProjectsOntoPlaneZDepth) {
  const Intrinsics k = test_k();
  for (int v : {0, 1, 239, 240, 479})
    for (int u : {0, 1, 319, 320, 639}) {
      const Vec3d p = backproject_pinhole(k, u, v, 2.5, DepthType::Z);
      EXPECT_NEAR(p.z(), -2.5, 1e-6) << u << "," << v;
    }
}

TEST(Camera, PlaneAtKnownDistanceBackProjectsOntoPlaneRange) {
  const Intrinsics k = test_k();
  for (int v : {0, 479})
    for (int u : {0, 639}) {
      const double r = z_to_range(k, u, v, 2.5);
      EXPECT_GT(r, 2.5);
      const Vec3d p = backproject_pinhole(k, u, v, r, DepthType::Range);
      EXPECT_NEAR(p.z(), -2.5, 1e-6);
      EXPECT_NEAR(p.norm(), r, 1e-9);
    }
}

TEST(Camera, PixelCentreConvention) {
  // The centre of pixel (cx - 0.5, cy - 0.5) is on the optical axis when cx = w/2.
  const Intrinsics k = test_k();
  const Vec3d p = backproject_pinhole(k, 319, 239, 1.0, DepthType::Z);
  EXPECT_NEAR(p.x(), -0.5 / 500, 1e-12);  // pixel centre at 319.5, left of the axis at 320
  EXPECT_NEAR(p.y(), 0.5 / 480, 1e-12);  // y up: a pixel above the axis has y > 0
}

TEST(Camera, ZRangeRoundTrip) {
  const Intrinsics k = test_k();
  for (int u : {0, 100, 639}) {
    const double z = 1.7;
    EXPECT_NEAR(range_to_z(k, u, 17, z_to_range(k, u, 17, z)), z, 1e-12);
  }
  EXPECT_NEAR(z_to_range(k, 319, 239, 3.0), 3.0 * std::sqrt(1 + 2 * 0.25 / (500.0 * 500.0) * 0 + 0.25 / 250000.0 + 0.25 / 230400.0), 1e-9);
}

TEST(Camera, ProjectInvertsBackProjection) {
  const Intrinsics k = test_k();
  const Vec3d p = backproject_pinhole(k, 17, 400, 3.0, DepthType::Z);
  auto px = k.project(p);
  ASSERT_TRUE(px);
  EXPECT_NEAR(px->x(), 17.5, 1e-9);
  EXPECT_NEAR(px->y(), 400.5, 1e-9);
  EXPECT_FALSE(k.project(Vec3d(0, 0, 1)));  // behind the camera
}

TEST(Camera, DistortionMatchesOpenCvModel) {
  Distortion d;
  d.k1 = 0.1;
  d.k2 = -0.01;
  d.p1 = 0.001;
  d.p2 = -0.002;
  const Vec2d xy(0.3, -0.2);
  const double r2 = 0.13;
  const double radial = 1 + 0.1 * r2 - 0.01 * r2 * r2;
  const Vec2d expect(0.3 * radial + 2 * 0.001 * 0.3 * -0.2 + -0.002 * (r2 + 2 * 0.09),
                     -0.2 * radial + 0.001 * (r2 + 2 * 0.04) + 2 * -0.002 * 0.3 * -0.2);
  EXPECT_NEAR((d.apply(xy) - expect).norm(), 0, 1e-12);
}

TEST(Camera, ScaledIntrinsicsCoAxial) {
  const Intrinsics k = test_k().scaled_to(160, 120);
  EXPECT_DOUBLE_EQ(k.fx, 125);
  EXPECT_DOUBLE_EQ(k.cx, 80);
  EXPECT_DOUBLE_EQ(k.fy, 120);
  EXPECT_DOUBLE_EQ(k.cy, 60);
}

TEST(Camera, ResizeKeepsVerticalFov) {
  const Intrinsics k = test_k().resized_keep_vfov(1280, 720);
  EXPECT_DOUBLE_EQ(k.fy, 480 * 1.5);
  EXPECT_DOUBLE_EQ(k.cx, 320 * 1.5 + (1280 - 640 * 1.5) / 2);
  EXPECT_DOUBLE_EQ(k.cy, 240 * 1.5);
}

TEST(Camera, SphericalRayConvention) {
  DepthGrid g;
  g.model = DepthModel::Spherical;
  g.w = 4;
  g.h = 2;
  g.sphere = {-0.4, 0.4, -0.2, 0.2};
  // Column 1's centre is at az = -0.4 + 1.5 * 0.2 = -0.1; row 0's at el = 0.2 - 0.5 * 0.2 = 0.1.
  const Vec3d r = g.unit_ray(1, 0);
  EXPECT_NEAR(r.x(), std::sin(-0.1) * std::cos(0.1), 1e-12);
  EXPECT_NEAR(r.y(), std::sin(0.1), 1e-12);
  EXPECT_NEAR(r.z(), -std::cos(-0.1) * std::cos(0.1), 1e-12);
  EXPECT_NEAR(g.angular_pitch(), 0.2, 1e-12);
}

TEST(Camera, RigidCheck) {
  Mat4d m = Mat4d::Identity();
  EXPECT_TRUE(is_rigid(m));
  m(0, 0) = 2;
  EXPECT_FALSE(is_rigid(m));
  m = Mat4d::Identity();
  m(1, 1) = -1;
  EXPECT_FALSE(is_rigid(m));  // a reflection
  m = Mat4d::Identity();
  m(0, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(is_rigid(m));
}

TEST(TexelImage, PlaneScanCornersOnPlaneInWorld) {
  for (DepthType t : {DepthType::Z, DepthType::Range}) {
    test::PlaneSpec spec;
    spec.type = t;
    spec.distance = 3.0;
    TexelImage s = test::make_plane_scan(spec);
    s.world_from_color(2, 3) = 1.0;  // camera at z = 1 looking down -z: the plane is at z = -2
    for (auto [u, v] : {std::pair{0, 0}, {spec.w - 1, 0}, {0, spec.h - 1}, {spec.w - 1, spec.h - 1}, {7, 9}})
      EXPECT_NEAR(s.point_world(u, v).z(), -2.0, 1e-6) << to_string(t) << " " << u << "," << v;
  }
}

TEST(TexelImage, ColorPixelOfCoAxialSampleIsItsOwnPixel) {
  TexelImage s = test::make_plane_scan({});
  auto px = s.color_pixel(s.point_sensor(5, 7));
  ASSERT_TRUE(px);
  EXPECT_NEAR(px->x(), 5.5, 1e-4);
  EXPECT_NEAR(px->y(), 7.5, 1e-4);
}

TEST(TexelImage, DepthToColorOffsetsTextureCoordinate) {
  TexelImage s = test::make_plane_scan({});
  s.color_from_depth(0, 3) = 0.1;  // colour camera 0.1 m to the left: points appear shifted right
  auto px = s.color_pixel(s.point_sensor(10, 10));
  ASSERT_TRUE(px);
  EXPECT_NEAR(px->x(), 10.5 + 60 * 0.1 / 2.0, 1e-4);
}

TEST(Camera, ClipFromCameraMatchesProjection) {
  const Intrinsics k = test_k();
  const Mat4d m = clip_from_camera(k, 0.1, 100);
  const Vec3d p(0.3, -0.2, -2.5);
  const Vec4d c = m * p.homogeneous();
  const auto px = k.project(p);
  ASSERT_TRUE(px);
  EXPECT_NEAR((c.x() / c.w() + 1) / 2 * k.w, px->x(), 1e-9);
  EXPECT_NEAR((1 - c.y() / c.w()) / 2 * k.h, px->y(), 1e-9);
  EXPECT_NEAR((m * Vec4d(0, 0, -0.1, 1)).z() / 0.1, -1, 1e-9);
  EXPECT_NEAR((m * Vec4d(0, 0, -100, 1)).z() / 100, 1, 1e-9);
}

TEST(Camera, GridPositionInvertsUnitRay) {
  DepthGrid pin;
  pin.w = 40;
  pin.h = 30;
  pin.pinhole.fx = pin.pinhole.fy = 35;
  pin.pinhole.cx = 20;
  pin.pinhole.cy = 15;
  DepthGrid sph;
  sph.model = DepthModel::Spherical;
  sph.w = 90;
  sph.h = 16;
  sph.sphere = {-1.5, 1.5, -0.3, 0.2};
  for (const DepthGrid* g : {&pin, &sph})
    for (int v : {0, 7, g->h - 1})
      for (int u : {0, 13, g->w - 1}) {
        const auto uv = g->position(2.5 * g->unit_ray(u, v));
        ASSERT_TRUE(uv.has_value());
        EXPECT_NEAR(uv->x(), u + 0.5, 1e-9);
        EXPECT_NEAR(uv->y(), v + 0.5, 1e-9);
      }
  EXPECT_FALSE(pin.position(Vec3d(0, 0, 1)).has_value());  // behind the sensor
}
