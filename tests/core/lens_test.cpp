// Images through a distorting lens (core/lens.h): the OpenCV model's inverse and the pinhole
// canvas a distorted view is drawn on.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "texel/core/lens.h"

using namespace texel;

namespace {

TEST(Distortion, UndistortInvertsApply) {
  const Distortion d{-0.25, 0.05, 0.01, 0, 0.002, -0.001};
  for (double x = -0.9; x <= 0.9; x += 0.15)
    for (double y = -0.7; y <= 0.7; y += 0.14) {
      const Vec2d xu(x, y);
      const std::optional<Vec2d> back = d.undistort(d.apply(xu));
      ASSERT_TRUE(back) << x << "," << y;
      EXPECT_LT((*back - xu).norm(), 1e-9);
    }
  // Beyond the fold of a strong barrel lens (r - 0.5 r^3 peaks at r = 0.816, r_d = 0.544) there is
  // no inverse on the lens's branch.
  EXPECT_FALSE((Distortion{-0.5}.undistort({0.6, 0})));
  EXPECT_TRUE((Distortion{-0.5}.undistort({0.5, 0})));
  // With k2 > 0 the polynomial rises again beyond the fold, so Newton could land on an outer branch
  // that also solves apply (r = 2.44 for r_d = 0.96): refused. The fold: 1 - 1.2 r^2 + 0.25 r^4 = 0.
  const Distortion folded{-0.4, 0.05};
  EXPECT_NEAR(folded.fold_radius(), std::sqrt((1.2 - std::sqrt(1.2 * 1.2 - 4 * 0.25)) / (2 * 0.25)), 1e-6);
  EXPECT_FALSE(folded.undistort({0.96, 0}));
  EXPECT_FALSE((Distortion{-0.5, 0.1}.undistort({0.66, 0})));
  EXPECT_EQ(Distortion{0.1}.fold_radius(), std::numeric_limits<double>::infinity());
}

// apply's Jacobian (which undistort's Newton steps use) is right for every term: undistort recovers
// the point to 1e-10 with all six coefficients on.
TEST(Distortion, NewtonConvergesWithEveryTerm) {
  const Distortion d{0.12, -0.03, 0.004, -0.0005, 0.002, -0.003};
  for (double x = -0.8; x <= 0.8; x += 0.2)
    for (double y = -0.6; y <= 0.6; y += 0.2) {
      const std::optional<Vec2d> u = d.undistort(d.apply({x, y}));
      ASSERT_TRUE(u);
      EXPECT_LT((*u - Vec2d(x, y)).norm(), 1e-10);
    }
}

TEST(Lens, CanvasCoversTheFieldAtLeastAtTheOutputDensity) {
  Intrinsics k{300, 300, 160, 120, 320, 240, Distortion{-0.3, 0.08}};
  const LensWarp barrel = plan_lens_warp(k);
  // Barrel: the field is wider than the pinhole's at the same focal length.
  EXPECT_GT(barrel.pinhole.w, 320);
  EXPECT_DOUBLE_EQ(barrel.pinhole.fx, 300);
  k.distortion = Distortion{0.4};
  const LensWarp pincushion = plan_lens_warp(k);
  // Pincushion compresses the edges: the canvas's focal length rises so that neighbouring output
  // pixels stay at least one canvas pixel apart.
  EXPECT_GT(pincushion.pinhole.fx, 300);
  const auto& mx = pincushion.map_x;
  double spacing = 1e9;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x + 1 < 320; ++x) spacing = std::min<double>(spacing, mx[y * 320 + x + 1] - mx[y * 320 + x]);
  EXPECT_GE(spacing, 0.99);
  // Every map position lies inside the canvas.
  for (size_t i = 0; i < mx.size(); ++i) {
    EXPECT_GE(mx[i], -0.5);
    EXPECT_LE(mx[i], pincushion.pinhole.w - 0.5);
  }
}

// A tiny view (sweep 29: --width 2 --height 2 through a barrel lens rendered nothing): the canvas's
// 2-pixel margins once outgrew its size cap, which then shrank its focal length sevenfold.
TEST(Lens, ATinyViewKeepsItsCanvasAtTheOutputDensity) {
  for (const auto& [width, n] : {std::pair{1, 1}, {2, 2}, {3, 2}, {8, 6}}) {
    const Intrinsics big{138.56, 138.56, 80, 60, 160, 120, Distortion{-0.2, 0.05}};
    const Intrinsics k = big.resized_keep_vfov(width, n);
    const LensWarp w = plan_lens_warp(k);
    EXPECT_DOUBLE_EQ(w.pinhole.fx, k.fx) << n;
    for (size_t i = 0; i < w.map_x.size(); ++i) {
      EXPECT_GE(w.map_x[i], 1.0) << n;  // inside the margin: bilinear support on canvas pixels
      EXPECT_LE(w.map_x[i], w.pinhole.w - 2.0) << n;
      EXPECT_GE(w.map_y[i], 1.0) << n;
      EXPECT_LE(w.map_y[i], w.pinhole.h - 2.0) << n;
    }
  }
}

// synth's true depth through a lens (warp_range_z): on a tilted plane the z and range at each output
// pixel's own ray, to float precision, where the nearest canvas pixel's are off by the plane's depth
// gradient; across a step edge one side's value, never one in between.
TEST(Lens, RangeAndZAtEachPixelsOwnRay) {
  const Intrinsics k{200, 200, 80, 60, 160, 120, Distortion{0.3, -0.05}};
  const LensWarp warp = plan_lens_warp(k);
  const Intrinsics& p = warp.pinhole;
  // The plane z = 2 / (1 - 0.5 x_n) (x_n = x / z): 1/z is affine in the image, as a plane's is.
  auto z_at = [](double xn) { return 2 / (1 - 0.5 * xn); };
  ImageF canvas(p.w, p.h, 2);
  for (int v = 0; v < p.h; ++v)
    for (int u = 0; u < p.w; ++u) {
      const double xn = (u + 0.5 - p.cx) / p.fx, yn = (v + 0.5 - p.cy) / p.fy, z = z_at(xn);
      canvas.at(u, v, 0) = static_cast<float>(z * std::sqrt(1 + xn * xn + yn * yn));
      canvas.at(u, v, 1) = static_cast<float>(z);
    }
  const ImageF exact = warp_range_z(warp, canvas), nearest = warp_image(warp, canvas, true);
  double worst = 0, worst_nearest = 0, worst_range = 0;
  for (int y = 0; y < k.h; ++y)
    for (int x = 0; x < k.w; ++x) {
      const Vec2d xu = *k.distortion.undistort({(x + 0.5 - k.cx) / k.fx, (y + 0.5 - k.cy) / k.fy});
      const double z = z_at(xu.x()), range = z * std::sqrt(1 + xu.squaredNorm());
      worst = std::max(worst, std::abs(exact.at(x, y, 1) - z) / z);
      worst_range = std::max(worst_range, std::abs(exact.at(x, y, 0) - range) / range);
      worst_nearest = std::max(worst_nearest, std::abs(nearest.at(x, y, 1) - z) / z);
    }
  std::printf("relative z error: %.2g (nearest %.2g), range %.2g\n", worst, worst_nearest, worst_range);
  EXPECT_LT(worst, 1e-5);
  EXPECT_LT(worst_range, 1e-5);
  EXPECT_GT(worst_nearest, 5e-4);  // the test tells the two apart (nearest: 1.3e-3)
  // A step: z 2 left of the canvas's centre column, 3 right of it.
  for (int v = 0; v < p.h; ++v)
    for (int u = 0; u < p.w; ++u) canvas.at(u, v, 1) = canvas.at(u, v, 0) = u < p.w / 2 ? 2.0f : 3.0f;
  const ImageF step = warp_range_z(warp, canvas);
  for (int y = 0; y < k.h; ++y)
    for (int x = 0; x < k.w; ++x) EXPECT_TRUE(step.at(x, y, 1) == 2.0f || step.at(x, y, 1) == 3.0f) << step.at(x, y, 1);
}

}  // namespace
