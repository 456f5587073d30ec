// CPU tessellation reference: holes, the discontinuity test at a step edge, normals.
#include <gtest/gtest.h>

#include "support/test_support.h"
#include "texel/io/dataset.h"
#include "texel/model/reliability.h"
#include "texel/model/tessellate.h"

using namespace texel;

namespace {
// A z-depth step: columns < w/2 at z0, the rest at z1.
TexelImage step_scan(double z0, double z1, int w = 40, int h = 30) {
  test::PlaneSpec spec;
  spec.w = w;
  spec.h = h;
  TexelImage s = test::make_plane_scan(spec);
  ImageF depth(w, h, 1);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) depth.at(u, v) = static_cast<float>(u < w / 2 ? z0 : z1);
  fill_pinhole_scan(s, depth, DepthType::Z, s.grid.pinhole);
  return s;
}
}  // namespace

TEST(Tessellate, FullPlaneKeepsEveryTriangle) {
  const TexelImage s = test::make_plane_scan({});
  const ScanMesh m = tessellate(s);
  EXPECT_EQ(m.indices.size() / 3, static_cast<size_t>(2 * 63 * 47));
  EXPECT_EQ(m.rejected, 0u);
  for (float a : m.triangle_reliability) EXPECT_NEAR(a, 1.0f, 1e-6);
}

TEST(Tessellate, SkipsSamplesWithoutReturn) {
  TexelImage s = test::make_plane_scan({});
  s.range[s.index(10, 10)] = 0;  // a hole removes the 6 triangles touching the sample
  const ScanMesh m = tessellate(s);
  EXPECT_EQ(m.indices.size() / 3, static_cast<size_t>(2 * 63 * 47 - 6));
  for (uint32_t i : m.indices) EXPECT_NE(i, s.index(10, 10));
}

TEST(Tessellate, StepEdgeTrianglesRejectedRestKept) {
  const TexelImage s = step_scan(2.0, 3.0);
  const ScanMesh m = tessellate(s);
  // One column of cells straddles the step: its 2 * (h - 1) triangles are rejected.
  EXPECT_EQ(m.rejected, static_cast<size_t>(2 * 29));
  EXPECT_EQ(m.indices.size() / 3, static_cast<size_t>(2 * 39 * 29 - 2 * 29));
  for (size_t t = 0; t < m.indices.size() / 3; ++t) {
    const int u0 = static_cast<int>(m.indices[3 * t] % 40), u1 = static_cast<int>(m.indices[3 * t + 2] % 40);
    EXPECT_FALSE(u0 < 20 && u1 >= 20) << "triangle across the step kept";
  }
}

TEST(Tessellate, SmallStepIsKept) {
  // A 1 mm step at 2 m is within noise: the surface is continuous.
  const TexelImage s = step_scan(2.0, 2.001);
  EXPECT_EQ(tessellate(s).rejected, 0u);
}

TEST(Tessellate, NormalsFaceTheSensorOnAPlane) {
  const TexelImage s = test::make_plane_scan({});
  const auto n = estimate_normals(s);
  for (int v = 0; v < s.grid.h; v += 7)
    for (int u = 0; u < s.grid.w; u += 7) {
      const Vec3f& nn = n[s.index(u, v)];
      EXPECT_NEAR(nn.z(), 1.0f, 1e-4) << u << "," << v;  // the plane z = -2 faces +z, towards the sensor
    }
}

TEST(Tessellate, NormalsAtStepDoNotMixSurfaces) {
  const TexelImage s = step_scan(2.0, 3.0);
  const auto n = estimate_normals(s);
  for (int u : {19, 20}) EXPECT_NEAR(n[s.index(u, 15)].z(), 1.0f, 1e-4);
}

TEST(Tessellate, TiltedPlaneNormal) {
  test::PlaneSpec spec;
  TexelImage s = test::make_plane_scan(spec);
  // z = 2 + 0.5 x (in camera axes, x right): the normal is (-0.5, 0, 1)/|.| flipped to face the sensor.
  ImageF depth(spec.w, spec.h, 1);
  for (int v = 0; v < spec.h; ++v)
    for (int u = 0; u < spec.w; ++u) {
      const double xn = (u + 0.5 - s.grid.pinhole.cx) / s.grid.pinhole.fx;
      depth.at(u, v) = static_cast<float>(2.0 / (1 - 0.5 * xn));
    }
  fill_pinhole_scan(s, depth, DepthType::Z, s.grid.pinhole);
  const Vec3f n = estimate_normals(s)[s.index(30, 20)];
  const Vec3f expect = Vec3f(0.5f, 0, 1).normalized();
  EXPECT_NEAR((n - expect).norm(), 0, 1e-3);
}

TEST(Reliability, TermsOnKnownValues) {
  EXPECT_NEAR(normal_accuracy(1.0), 1.0, 1e-12);
  EXPECT_NEAR(normal_accuracy(std::cos(60 * kDeg)), 0.5, 1e-12);
  EXPECT_NEAR(normal_accuracy(std::cos(85 * kDeg)), 0.0, 1e-12);
  EXPECT_NEAR(pov_confidence(-0.3), 0.0, 1e-12);
  EXPECT_NEAR(range_confidence(0.01, 0.02), 0.5, 1e-12);
  EXPECT_NEAR(range_confidence(0.03, 0.02), 1.0, 1e-12);
  EXPECT_NEAR(triangle_reliability(2.9), 1.0, 1e-12);
  EXPECT_NEAR(triangle_reliability(4.5), 0.5, 1e-12);
  EXPECT_NEAR(triangle_reliability(6.0), 0.0, 1e-12);
  ReliabilityParams p;
  // beta = 8: a scan 24 degrees off the viewing direction weighs about half.
  EXPECT_NEAR(powe(std::cos(24 * kDeg), p.beta), 0.49, 0.01);
  p.beta = 0;
  EXPECT_DOUBLE_EQ(reliability(0.5, 0.0, 1.0, 1.0, p), 0.5);  // pow(0, 0) coded as 1
}
