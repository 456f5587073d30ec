// The eye through a distorting lens (render/lens_warp.h): a scan seen from its own distorted colour
// camera shows its colour image pixel for pixel, which a pinhole eye cannot.
#include <array>
#include <cmath>
#include <set>

#include "render/render_support.h"
#include "texel/io/dataset.h"

using namespace texel;
using namespace texel::test;
using render::Compositor;
using render::Mode;

namespace {

// A plane 2 m in front of a wide pinhole depth grid, textured by a 160x120 colour camera with
// barrel and tangential distortion; the colour image is a smooth pattern in image coordinates.
TexelModel distorted_plane(const Distortion& d, double tilt = 0) {
  TexelImage s;
  s.name = "distorted";
  Intrinsics ck{120, 120, 80, 60, 160, 120, d};
  s.color_intrinsics = ck;
  s.color = ImageU8(ck.w, ck.h, 3);
  for (int y = 0; y < ck.h; ++y)
    for (int x = 0; x < ck.w; ++x) {
      const double px = 2 * M_PI * (x + 0.5), py = 2 * M_PI * (y + 0.5);
      s.color.at(x, y, 0) = static_cast<uint8_t>(std::lround(128 + 100 * std::sin(px / 17) * std::cos(py / 23)));
      s.color.at(x, y, 1) = static_cast<uint8_t>(std::lround(128 + 100 * std::cos(px / 29 + py / 31)));
      s.color.at(x, y, 2) = static_cast<uint8_t>(std::lround(128 + 60 * std::sin(py / 13)));
    }
  // The plane z = 2 + tilt x (camera axes): z = 2 / (1 - tilt x_n) along the ray through x_n.
  Intrinsics dk{50, 50, 48, 40, 96, 80, {}};
  ImageF depth(dk.w, dk.h, 1);
  for (int v = 0; v < dk.h; ++v)
    for (int u = 0; u < dk.w; ++u) depth.at(u, v) = static_cast<float>(2.0 / (1 - tilt * (u + 0.5 - dk.cx) / dk.fx));
  fill_pinhole_scan(s, depth, DepthType::Z, dk);
  return make_model({std::move(s)});
}

// PSNR of the rendered RGB against the colour image over covered pixels, and the covered fraction.
std::pair<double, double> against_color(const ImageU8& r, const ImageU8& color) {
  double se = 0;
  size_t n = 0;
  for (int y = 0; y < r.h; ++y)
    for (int x = 0; x < r.w; ++x) {
      if (r.at(x, y, 3) < 255) continue;
      ++n;
      for (int c = 0; c < 3; ++c) se += std::pow(double(r.at(x, y, c)) - color.at(x, y, c), 2);
    }
  const double mse = se / std::max<size_t>(1, 3 * n);
  return {10 * std::log10(255.0 * 255.0 / std::max(mse, 1e-12)), double(n) / (r.w * r.h)};
}

TEST(Lens, ScanSeenThroughItsOwnDistortedCameraShowsItsImage_gltest) {
  const Distortion d{-0.25, 0.05, 0, 0, 0.002, -0.001};
  const TexelModel m = distorted_plane(d);
  const CameraView v = m.scan_view(0);
  ASSERT_TRUE(v.intrinsics.distortion.any());
  CameraView pinhole = v;
  pinhole.intrinsics.distortion = {};
  for (Mode mode : {Mode::Default, Mode::Best, Mode::Blend})
    for (int samples : {1, 4}) {
      const auto [warped, cover] = against_color(render_with(m, v, mode, Compositor::Passes, samples).rgba, m.scans[0].color);
      const double plain =
          against_color(render_with(m, pinhole, mode, Compositor::Passes, samples).rgba, m.scans[0].color).first;
      std::printf("%s, %d samples: through the lens %.1f dB (%.1f %% covered), pinhole %.1f dB\n",
                  render::to_string(mode), samples, warped, 100 * cover, plain);
      EXPECT_GT(warped, 30.0);
      // The scan has colour only inside its image (DESIGN.md §3), so the warp's bilinear taps at
      // the image's edge meet uncovered canvas: the outermost ring is partly covered (1-1.5 %).
      EXPECT_GT(cover, 0.98);
      EXPECT_GT(warped, plain + 10.0);
    }
}

// On a tilted plane the z-depth varies across the image, so it also checks where each output pixel
// looks: its undistorted ray, not its pinhole one (which is off by up to 0.05 m here).
TEST(Lens, DepthThroughTheLensIsTheViewAxisDepth_gltest) {
  const double tilt = 0.4;
  const TexelModel m = distorted_plane(Distortion{-0.25, 0.05}, tilt);
  const CameraView v = m.scan_view(0);
  const Intrinsics& k = v.intrinsics;
  const render::RenderResult r = render_with(m, v, Mode::Best, Compositor::Passes, 4);
  int checked = 0;
  double worst_pinhole = 0;
  for (int y = 2; y < r.depth.h - 2; y += 7)
    for (int x = 2; x < r.depth.w - 2; x += 7) {
      if (r.rgba.at(x, y, 3) < 255) continue;
      const Vec2d xd((x + 0.5 - k.cx) / k.fx, (y + 0.5 - k.cy) / k.fy);
      const double z = 2 / (1 - tilt * k.distortion.undistort(xd)->x());
      EXPECT_NEAR(r.depth.at(x, y), z, 2e-3 * z) << x << "," << y;
      worst_pinhole = std::max(worst_pinhole, std::abs(2 / (1 - tilt * xd.x()) - z));
      ++checked;
    }
  EXPECT_GT(checked, 300);
  EXPECT_GT(worst_pinhole, 0.02);  // the test tells the two apart
  // scan-id's colours are labels (nearest), its depth is not: the same depth as every other mode's
  // at each pixel's own ray (the nearest canvas pixel's is off by its depth gradient).
  for (int samples : {1, 4}) {
    const render::RenderResult d = render_with(m, v, Mode::Default, Compositor::Passes, samples);
    const render::RenderResult s = render_with(m, v, Mode::ScanId, Compositor::Passes, samples);
    double worst = 0;
    for (int y = 0; y < d.depth.h; ++y)
      for (int x = 0; x < d.depth.w; ++x)
        if (d.rgba.at(x, y, 3) == 255 && s.rgba.at(x, y, 3) == 255)
          worst = std::max(worst, double(std::abs(d.depth.at(x, y) - s.depth.at(x, y))));
    std::printf("%d samples: scan-id's depth against default's: largest difference %.2g m\n", samples, worst);
    EXPECT_LT(worst, 1e-5);
  }
}

// A lens that barely bends takes the canvas path with sub-samples on canvas pixel centres: the
// image of the pinhole path, with no resampling blur.
TEST(Lens, AlmostPinholeLensGivesThePinholeImage_gltest) {
  const TexelModel m = distorted_plane(Distortion{-0.25, 0.05});
  CameraView pinhole = m.scan_view(0);
  pinhole.intrinsics.distortion = {};
  CameraView almost = pinhole;
  almost.intrinsics.distortion.k1 = 1e-9;
  for (int samples : {1, 4}) {
    const auto a = render_with(m, pinhole, Mode::Blend, Compositor::Passes, samples);
    const auto b = render_with(m, almost, Mode::Blend, Compositor::Passes, samples);
    std::printf("%d samples: max difference %d\n", samples, max_abs_diff(a.rgba, b.rgba));
    EXPECT_LE(max_abs_diff(a.rgba, b.rgba), 2);
  }
}

// A lens that folds inside the image: beyond the fold there is no ray (uncovered, not an outer
// branch's wrong ray); options are checked as the user gave them.
TEST(Lens, FoldedLensLeavesTheCornersUncoveredAndOptionsAreChecked_gltest) {
  const TexelModel m = distorted_plane(Distortion{-0.25, 0.05});
  CameraView v = m.scan_view(0);
  v.intrinsics.distortion = Distortion{-0.9, 0.1};  // folds at r = 0.63 (r_d 0.41); the corner is at r_d 0.83
  const auto r = render_with(m, v, Mode::Blend, Compositor::Passes, 4);
  EXPECT_EQ(r.rgba.at(0, 0, 3), 0);
  EXPECT_EQ(r.rgba.at(v.intrinsics.w - 1, v.intrinsics.h - 1, 3), 0);
  EXPECT_EQ(r.rgba.at(v.intrinsics.w / 2, v.intrinsics.h / 2, 3), 255);
  render::Renderer renderer(gl(), m);
  render::RenderOptions o;
  o.samples = 2;
  EXPECT_NE(error_of([&] { renderer.render(v, o); }).find("--samples"), std::string::npos);
  o.samples = 16;
  o.lod_pixels = 20;  // allowed; the canvas's own (x4) value is not checked against the limit
  EXPECT_NO_THROW(renderer.render(v, o));
}

}  // namespace

// scan-id through the lens at 4 samples: each output pixel takes its block's majority label (the
// warp's box average made colours of no scan where two scans z-fight on one plane).
TEST(Lens, ScanIdThroughTheLensShowsOnlyLabels_gltest) {
  const TexelModel one = distorted_plane({-0.25, 0.05, 0, 0, 0.002, -0.001});
  TexelImage a = one.scans[0], b = one.scans[0];
  b.name = "second";
  b.world_from_color(0, 3) += 0.05;
  const TexelModel m = make_model({a, b});
  const ImageU8 r = render_with(m, m.scan_view(0), Mode::ScanId, Compositor::Passes, 4).rgba;
  std::set<std::array<uint8_t, 3>> labels;  // the colours of fully covered pixels
  for (int y = 0; y < r.h; ++y)
    for (int x = 0; x < r.w; ++x)
      if (r.at(x, y, 3) == 255) labels.insert({r.at(x, y, 0), r.at(x, y, 1), r.at(x, y, 2)});
  EXPECT_EQ(labels.size(), 2u);
  size_t odd = 0;
  for (int y = 0; y < r.h; ++y)
    for (int x = 0; x < r.w; ++x)
      odd += r.at(x, y, 3) > 0 && !labels.count({r.at(x, y, 0), r.at(x, y, 1), r.at(x, y, 2)});
  EXPECT_EQ(odd, 0u) << "pixels show colours that are no scan's label";
}
