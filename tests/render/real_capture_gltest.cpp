// Leave-one-out on the real 7-Scenes capture: scan k's colour camera rendered from its
// neighbours; best and blend must be closer to scan k's photo than default is.
#include "render/render_support.h"
#include "texel/core/error.h"
#include "texel/eval/metrics.h"
#include "texel/io/dataset.h"
#include "texel/render/view_select.h"

using namespace texel;
using namespace texel::test;
using render::Mode;

TEST(RealCapture, SevenScenesLeaveOneOutBestAndBlendBeatDefault) {
  TexelModel full;
  try {
    full = load_dataset(data_dir() / "7scenes-redkitchen-20");
  } catch (const Error& e) {
    GTEST_SKIP() << "7-Scenes importer not in this build: " << e.what();
  }
  // Scan 10 and its six nearest frames (every copied frame is ~7 cm from the next).
  TexelModel m = full;
  m.scans.assign(full.scans.begin() + 7, full.scans.begin() + 14);
  m.finalize();
  const int k = 3;
  const TexelImage& held = m.scans[k];
  ImageU8 mask(held.color.w, held.color.h, 1, 0);
  for (int y = 0; y < mask.h; ++y)
    for (int x = 0; x < mask.w; ++x) {
      const int u = x * held.grid.w / mask.w, v = y * held.grid.h / mask.h;
      mask.at(x, y) = held.valid(u, v) ? 255 : 0;
    }
  render::Renderer r(gl(), m);
  const CameraView view = m.scan_view(k);
  double db[3] = {0, 0, 0};
  const Mode modes[3] = {Mode::Default, Mode::Best, Mode::Blend};
  for (int i = 0; i < 3; ++i) {
    render::RenderOptions o;
    o.mode = modes[i];
    o.samples = 1;
    o.exclude_scans = {k};
    const auto res = r.render(view, o);
    db[i] = eval::psnr(res.rgba, held.color, &mask);
    std::printf("7-Scenes %s, scan %s left out: PSNR %.2f dB over its valid depth (coverage %.3f), %.0f ms\n",
                render::to_string(modes[i]), held.name.c_str(), db[i], eval::coverage(res.rgba, &mask), res.gpu_ms);
  }
  EXPECT_GT(db[1], db[0]);
  EXPECT_GT(db[2], db[0]);
}

// A capture far from its world's origin (UTM-like coordinates, 5e6 m) renders as it does near
// it: the GPU's coordinates are offsets from the model's centre, computed in double. In float
// world coordinates the vertices would snap to 0.5 m there. So does one a few km out (the offsets
// were once taken only beyond 1e4 m, and this capture at 9990 m rendered at 28.7 dB).
TEST(RealCapture, FarFromTheWorldOriginRendersAsNearIt) {
  const TexelModel near = load_dataset(data_dir() / "open3d-icl-livingroom-5");
  for (const Vec3d& offset : {Vec3d(451234.5, 5201234.25, 312.0), Vec3d(9990, 9990, 9990)}) {
    Mat4d shift = Mat4d::Identity();
    shift.block<3, 1>(0, 3) = offset;
    TexelModel far = near;
    for (TexelImage& s : far.scans) s.world_from_color = shift * s.world_from_color;
    far.finalize();
    ASSERT_GT(far.bounds.lo.maxCoeff(), 9e3);
    CameraView view = render::resize_view(near.scan_view(2), 160, 120);
    CameraView far_view = view;
    far_view.world_from_camera = shift * view.world_from_camera;
    for (const Mode mode : {Mode::Default, Mode::Blend}) {
      const auto a = render_with(near, view, mode, render::Compositor::Passes);
      const auto b = render_with(far, far_view, mode, render::Compositor::Passes);
      const double p = psnr_rgb(a.rgba, b.rgba);
      std::printf("%s: near vs far (%.3g m) PSNR %.2f dB, max difference %d\n", render::to_string(mode), offset.norm(), p,
                  max_abs_diff(a.rgba, b.rgba));
      EXPECT_GT(p, 50) << render::to_string(mode) << " at " << offset.norm() << " m";
      for (size_t i = 0; i < a.depth.data.size(); i += 97)
        EXPECT_NEAR(a.depth.data[i], b.depth.data[i], 1e-3) << render::to_string(mode) << " depth " << i;
    }
  }
}

// The same capture in units a thousand times smaller or 1e5 times larger (ranges, poses and the
// noise model scaled alike) renders the same image: the near plane follows the model's extent (a
// fixed 1 mm clipped a model 0.5 mm deep away), and the layers' eye rays are taken in camera axes
// (the difference of two world points lost a pixel with the eye 300 km from the model).
TEST(RealCapture, AModelInAnyUnitRendersAsInMetres) {
  const TexelModel metres = load_dataset(data_dir() / "open3d-icl-livingroom-5");
  const CameraView view = render::resize_view(metres.scan_view(2), 160, 120);
  const Mode modes[2] = {Mode::Best, Mode::Blend};
  const render::Compositor compositors[2] = {render::Compositor::Passes, render::Compositor::Projective};
  ImageU8 reference[2][2];
  for (int i = 0; i < 2; ++i)
    for (int c = 0; c < 2; ++c) reference[i][c] = render_with(metres, view, modes[i], compositors[c]).rgba;
  for (const double s : {1e-4, 1e5}) {
    TexelModel m = metres;
    for (TexelImage& scan : m.scans) {
      for (float& r : scan.range) r = static_cast<float>(r * s);
      scan.world_from_color.block<3, 1>(0, 3) *= s;
      scan.color_from_depth.block<3, 1>(0, 3) *= s;
      scan.noise.sigma0 *= s;
      scan.noise.sigma1 /= s;
    }
    m.finalize();
    CameraView v = view;
    v.world_from_camera.block<3, 1>(0, 3) *= s;
    for (int i = 0; i < 2; ++i)
      for (int c = 0; c < 2; ++c) {
        const ImageU8& a = reference[i][c];
        const auto b = render_with(m, v, modes[i], compositors[c]);
        const double p = psnr_rgb(a, b.rgba);
        std::printf("scale %g, %s, %s: PSNR %.2f dB against metres, coverage %.3f / %.3f\n", s,
                    render::to_string(modes[i]), render::to_string(compositors[c]), p, eval::coverage(a),
                    eval::coverage(b.rgba));
        EXPECT_GT(p, 50) << s << " " << render::to_string(modes[i]) << " " << render::to_string(compositors[c]);
        EXPECT_NEAR(eval::coverage(a), eval::coverage(b.rgba), 1e-3);
      }
  }
}

// A telephoto view from 100 km (3e4 times the capture's size away, framed as scan 2's view frames
// it) renders alike in every compositor: the depth planes hug the model and full-screen passes
// rebuild points from the near plane, not from the eye, whose position keeps only ~1e-7 of its
// distance. Rebuilt from the eye, passes and lists agreed to 30 dB on the synth room from there.
TEST(RealCapture, ATelephotoViewFromFarAwayRendersAlikeInEveryCompositor) {
  const TexelModel m = load_dataset(data_dir() / "open3d-icl-livingroom-5");
  const CameraView near = render::resize_view(m.scan_view(2), 160, 120);
  const Vec3d behind = near.world_from_camera.block<3, 1>(0, 2);  // camera +z: away from the view
  const double d0 = ((m.bounds.lo + m.bounds.hi) / 2 - near.world_from_camera.block<3, 1>(0, 3)).dot(-behind);
  ASSERT_GT(d0, 0.5);
  auto far_view = [&](double distance) {
    CameraView v = near;
    v.world_from_camera.block<3, 1>(0, 3) += distance * behind;
    v.intrinsics.fx *= (distance + d0) / d0;
    v.intrinsics.fy *= (distance + d0) / d0;
    return v;
  };
  const CameraView far = far_view(1e5);
  for (const Mode mode : {Mode::Best, Mode::Blend}) {
    const auto lists = render_with(m, far, mode, render::Compositor::Lists);
    EXPECT_GT(eval::coverage(lists.rgba), 0.5) << render::to_string(mode);
    ImageU8 passes_far;
    for (const render::Compositor c : {render::Compositor::Passes, render::Compositor::Projective}) {
      const auto b = render_with(m, far, mode, c);
      if (c == render::Compositor::Passes) passes_far = b.rgba;
      const double p = psnr_rgb(lists.rgba, b.rgba);
      std::printf("100 km, %s: %s against lists PSNR %.2f dB\n", render::to_string(mode), render::to_string(c), p);
      // From the eye: 40.9 / 38.8 dB (best), 42.2 / 42.0 dB (blend).
      EXPECT_GT(p, c == render::Compositor::Passes ? 55 : 50) << render::to_string(mode) << " " << render::to_string(c);
    }
    // And as from 10 km, where the view is as near orthographic (0.05 % apart in scale over the room).
    const auto passes_10km = render_with(m, far_view(1e4), mode, render::Compositor::Passes);
    const double p = psnr_rgb(passes_10km.rgba, passes_far);
    std::printf("%s, passes: 10 km against 100 km PSNR %.2f dB\n", render::to_string(mode), p);
    EXPECT_GT(p, 55) << render::to_string(mode);  // from the eye: 41.0 / 42.2 dB
  }
}
