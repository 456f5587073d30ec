// CPU tessellation reference: holes, the discontinuity test at a step edge, normals.
#include <gtest/gtest.h>

#include "support/test_support.h"
#include "texel/io/dataset.h"
#include "texel/model/free_space.h"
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

namespace {
// Scan 0: a 0.3 m z-step at x = 0 (its triangles across the step are stretched but kept,
// rho about 5); scan 1: the far plane seen from 0.3 m to the side, which looks past the step's
// skirt to the plane behind it. Little noise, so that the margins are clear.
TexelModel skirt_model() {
  TexelModel m;
  m.scans.push_back(step_scan(2.0, 2.3));
  test::PlaneSpec far;
  far.w = 40;
  far.h = 30;
  far.distance = 2.3;
  m.scans.push_back(test::make_plane_scan(far));
  m.scans[1].world_from_color.block<3, 1>(0, 3) = Vec3d(0.3, 0, 0);
  for (TexelImage& s : m.scans) s.noise = {0.001, 0};
  return m;
}
}  // namespace

TEST(FreeSpace, APointInFrontOfAnotherScansSurfaceIsSeenThrough) {
  const TexelModel m = skirt_model();
  const FreeSpace fs(m);
  const TexelImage& a = m.scans[0];
  // Scan 1 sees the plane z = -2.3 around x = 0: a point 0.2 m in front of it is free space, one
  // on it or behind it is not, and nothing is seen through by its own scan.
  EXPECT_TRUE(fs.seen_through(a, Vec3d(0.0, 0.0, -2.1)));
  EXPECT_FALSE(fs.seen_through(a, Vec3d(0.0, 0.0, -2.3)));
  EXPECT_FALSE(fs.seen_through(a, Vec3d(0.0, 0.0, -2.5)));
  // Within the noise and footprint margin (about 0.12 m here): not evidence.
  EXPECT_FALSE(fs.seen_through(a, Vec3d(0.0, 0.0, -2.22)));
  EXPECT_FALSE(fs.seen_through(m.scans[1], Vec3d(0.0, 0.0, -2.1)));
  // Outside scan 1's grid, or with scan 1 left out: no evidence.
  EXPECT_FALSE(fs.seen_through(a, Vec3d(5.0, 0.0, -2.1)));
  EXPECT_FALSE(FreeSpace(m, {1}).seen_through(a, Vec3d(0.0, 0.0, -2.1)));
}

TEST(FreeSpace, DropsTheSkirtAnotherScanSeesThroughAndNothingElse) {
  const TexelModel m = skirt_model();
  std::vector<uint32_t> idx;
  std::vector<float> a_t;
  const size_t rejected_alone = surviving_triangles(m.scans[0], idx, a_t);
  const size_t kept_alone = a_t.size();
  // The skirt (rho about 5) is drawn without evidence...
  EXPECT_EQ(rejected_alone, 0u);
  size_t skirt = 0;
  for (float x : a_t) skirt += x < 0.99f;
  EXPECT_EQ(skirt, static_cast<size_t>(2 * (30 - 1)));
  // ...and with scan 1's, its triangles nearer scan 0 (centres 0.2 m in front of the far plane)
  // are dropped, those centred 0.1 m in front (within the margin) and every flat one are kept.
  const FreeSpace fs(m);
  idx.clear();
  a_t.clear();
  const size_t rejected = surviving_triangles(m.scans[0], idx, a_t, &fs);
  EXPECT_GE(rejected, static_cast<size_t>(20));
  EXPECT_LE(rejected, static_cast<size_t>(30 - 1));
  EXPECT_EQ(a_t.size() + rejected, kept_alone);
  size_t flat = 0;
  for (float x : a_t) flat += x >= 0.99f;
  EXPECT_EQ(flat, kept_alone - skirt);
  // Scan 1 left out of the evidence: as without it; scan 1's own flat triangles: all kept.
  const FreeSpace without(m, {1});
  idx.clear();
  a_t.clear();
  EXPECT_EQ(surviving_triangles(m.scans[0], idx, a_t, &without), 0u);
  idx.clear();
  a_t.clear();
  EXPECT_EQ(surviving_triangles(m.scans[1], idx, a_t, &fs), 0u);
}
