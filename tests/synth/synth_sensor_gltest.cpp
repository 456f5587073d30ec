// The simulated ladar on scenes of known geometry: linear depth, beam footprint, noise.
#include <gtest/gtest.h>

#include <cmath>

#include "support/test_support.h"
#include "synth/synth_support.h"
#include "texel/gpu/context.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"
#include "texel/synth/scene_renderer.h"
#include "texel/synth/sensor.h"

using namespace texel;
using namespace texel::synth;

namespace {

// A large planar quad through p0 with unit normal n.
void add_plane(Scene& s, const Vec3d& p0, const Vec3d& n, double half) {
  const Vec3d a = n.unitOrthogonal(), b = n.cross(a);
  add_quad(s, p0 - half * a - half * b, 2 * half * a, 2 * half * b, 1.0, 0);
}

// Range along the unit ray d from the origin to the plane (p0, n).
double ray_plane(const Vec3d& d, const Vec3d& p0, const Vec3d& n) { return n.dot(p0) / n.dot(d); }

}  // namespace

// Noise-free, beam-free scans of a frontal and a tilted plane: the written depth (z or range),
// loaded back, matches ray-plane intersection to 1e-4 m at the centre, the corners and
// everywhere; so does the ground-truth z of the test view.
TEST(SynthLadar, PlaneDepthIsLinearAndExactForZAndRange) {
  const auto dir = test::temp_dir();
  const Vec3d n_tilt = Vec3d(0.3, 0.2, 1).normalized();
  struct Case {
    Vec3d p0, n;
  } cases[] = {{Vec3d(0, 0, -2.5), Vec3d(0, 0, 1)}, {Vec3d(0, 0, -3), n_tilt}};
  for (const Case& c : cases) {
    Scene scene = test::flat_scene();
    add_plane(scene, c.p0, c.n, 40);
    for (const DepthType type : {DepthType::Z, DepthType::Range}) {
      SynthOptions o = test::small_options();
      o.scans = 1;
      o.color_w = 80, o.color_h = 60, o.depth_w = 40, o.depth_h = 30;
      o.ladar.sigma0 = o.ladar.sigma1 = 0;
      o.ladar.beam_sigma = 0;
      o.depth_type = type;
      o.poses.kind = PoseKind::File;
      o.poses.file = test::write_pose_file(dir, {Mat4d::Identity()});
      const auto out = dir / "out";
      synthesize(scene, o, out);
      const TexelModel model = load_dataset(out);
      ASSERT_EQ(model.scans.size(), 1u);
      const TexelImage& s = model.scans[0];
      ASSERT_EQ(s.grid.w, 40);
      const Intrinsics k = s.grid.pinhole;
      const DepthImage raw = load_depth(s.depth_path, std::nullopt);
      double worst = 0;
      for (int v = 0; v < s.grid.h; ++v)
        for (int u = 0; u < s.grid.w; ++u) {
          ASSERT_TRUE(s.valid(u, v)) << u << "," << v;
          const double exact = ray_plane(s.unit_ray(u, v), c.p0, c.n);
          const double err = std::abs(s.range[s.index(u, v)] - exact);
          worst = std::max(worst, err);
          const bool probe = (u == 0 || u == s.grid.w - 1 || u == s.grid.w / 2) && (v == 0 || v == s.grid.h - 1 || v == s.grid.h / 2);
          if (probe) {
            EXPECT_LT(err, 1e-4) << "pixel " << u << "," << v << " " << to_string(type);
          }
          const double file_exact = type == DepthType::Z ? range_to_z(k, u, v, exact) : exact;
          EXPECT_NEAR(raw.values.at(u, v), file_exact, 1e-4);
        }
      EXPECT_LT(worst, 1e-4) << to_string(type);

      // Ground-truth z of the test view (a pose between the scans) against the same plane.
      ASSERT_EQ(model.test_views.size(), 1u);
      const CameraView& tv = model.test_views[0];
      const DepthImage gz = load_depth(tv.depth_path, tv.depth_scale);
      const Mat4d& m = tv.world_from_camera;
      double worst_gt = 0;
      for (int v = 0; v < gz.values.h; ++v)
        for (int u = 0; u < gz.values.w; ++u) {
          const Vec3d ray_cam = tv.intrinsics.ray(u + 0.5, v + 0.5);
          const Vec3d o_w = m.block<3, 1>(0, 3), d_w = m.block<3, 3>(0, 0) * ray_cam;
          const double t = c.n.dot(c.p0 - o_w) / c.n.dot(d_w);  // ray_cam has z = -1: t is z
          worst_gt = std::max(worst_gt, std::abs(gz.values.at(u, v) - t));
        }
      EXPECT_LT(worst_gt, 1e-4);
    }
  }
}

class SynthLadarGl : public ::testing::Test {
 protected:
  void SetUp() override { ctx_ = gpu::create_headless_context(); }
  std::unique_ptr<gpu::Context> ctx_;
};

// A step edge: near wall (2 m) on the left half, far wall (3 m) behind. With a beam, pixels
// beside the edge mix the two depths and lie between them; without one there are none. Away
// from the edge (image borders included) the depth stays on its plane within millimetres.
TEST_F(SynthLadarGl, BeamMakesMixedPixelsOnlyAtTheEdge) {
  Scene scene = test::flat_scene();
  test::add_wall(scene, 2.0, 20, -20, 0);
  test::add_wall(scene, 3.0, 20);
  SceneRenderer renderer(scene);
  SynthOptions so;
  so.depth_w = 48, so.depth_h = 36;
  const Intrinsics k = so.depth_intrinsics();
  for (const double beam : {0.0, 0.7, 1.5}) {
    LadarOptions lo;
    lo.sigma0 = lo.sigma1 = 0;
    lo.beam_sigma = beam;
    const ImageF range = simulate_ladar(renderer, k, Mat4d::Identity(), lo, 1);
    int mixed = 0, rows_with_mixed = 0;
    double worst_pure = 0;
    for (int v = 0; v < k.h; ++v) {
      int in_row = 0;
      for (int u = 0; u < k.w; ++u) {
        ASSERT_GT(range.at(u, v), 0) << u << "," << v;
        const double z = range_to_z(k, u, v, range.at(u, v));
        ASSERT_GE(z, 2.0 - 0.01);
        ASSERT_LE(z, 3.0 + 0.01);
        const double off_plane = std::min(std::abs(z - 2), std::abs(z - 3));
        if (beam == 0) {
          EXPECT_LT(off_plane, 1e-4) << u << "," << v;
        } else if (std::abs(u + 0.5 - k.w / 2.0) > 3 * beam + 1) {
          // Away from the edge the footprint sees one plane, also at the image border (the
          // render has a margin): the mean range along the beam is the plane's within mm.
          EXPECT_LT(off_plane, 0.005) << u << "," << v << " beam " << beam;
          worst_pure = std::max(worst_pure, off_plane);
        }
        if (z > 2.01 && z < 2.99) {
          ++in_row;
          EXPECT_LE(std::abs(u + 0.5 - k.w / 2.0), 3 * beam + 1) << "mixed pixel far from the edge at " << u;
        }
      }
      mixed += in_row;
      rows_with_mixed += in_row > 0;
    }
    if (beam == 0) EXPECT_EQ(mixed, 0);
    else EXPECT_EQ(rows_with_mixed, k.h) << "beam " << beam;
    std::printf("beam %.1f: %d mixed pixels, worst z error away from the edge %.2g m\n", beam, mixed, worst_pure);
  }
}

// Noise: over a plane, (measured - true) / (sigma0 + sigma1 r^2) has unit standard deviation
// (within 5 %) and zero mean; dropout removes its share of returns; seeds matter.
TEST_F(SynthLadarGl, NoiseMatchesModelAndDropoutRate) {
  Scene scene = test::flat_scene();
  test::add_wall(scene, 3.0, 30);
  SceneRenderer renderer(scene);
  SynthOptions so;
  so.depth_w = 96, so.depth_h = 72;
  const Intrinsics k = so.depth_intrinsics();
  LadarOptions exact;
  exact.sigma0 = exact.sigma1 = 0;
  exact.beam_sigma = 0;
  const ImageF truth = simulate_ladar(renderer, k, Mat4d::Identity(), exact, 1);
  LadarOptions lo = exact;
  lo.sigma0 = 0.01;
  lo.sigma1 = 0.002;
  const ImageF noisy = simulate_ladar(renderer, k, Mat4d::Identity(), lo, 7);
  double sum = 0, sum2 = 0, raw2 = 0;
  const size_t n = truth.data.size();
  for (size_t i = 0; i < n; ++i) {
    const double r = truth.data[i], sigma = lo.sigma0 + lo.sigma1 * r * r;
    const double e = (noisy.data[i] - r) / sigma;
    sum += e;
    sum2 += e * e;
    raw2 += (noisy.data[i] - r) * (noisy.data[i] - r);
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  std::printf("normalised noise: mean %.4f, sd %.4f over %zu samples; raw sd %.5f m (model at 3 m: %.5f)\n", mean, sd, n,
              std::sqrt(raw2 / n), lo.sigma0 + lo.sigma1 * 9);
  EXPECT_NEAR(sd, 1.0, 0.05);
  EXPECT_NEAR(mean, 0.0, 0.05);

  const ImageF other = simulate_ladar(renderer, k, Mat4d::Identity(), lo, 8);
  EXPECT_NE(other.data, noisy.data);
  EXPECT_EQ(simulate_ladar(renderer, k, Mat4d::Identity(), lo, 7).data, noisy.data);

  lo.dropout = 0.2;
  const ImageF dropped = simulate_ladar(renderer, k, Mat4d::Identity(), lo, 7);
  size_t lost = 0;
  for (size_t i = 0; i < n; ++i) {
    lost += dropped.data[i] == 0;
    if (dropped.data[i] != 0) {
      EXPECT_EQ(dropped.data[i], noisy.data[i]);  // same noise stream
    }
  }
  EXPECT_NEAR(static_cast<double>(lost) / n, 0.2, 0.02);

  LadarOptions limited = exact;
  limited.max_range = 2.9;
  const ImageF none = simulate_ladar(renderer, k, Mat4d::Identity(), limited, 1);
  for (float r : none.data) EXPECT_EQ(r, 0.0f);
}
