// The reliability ranking on constructed scenes (issue 3): interleaving in `default`, the more
// reliable scan in `best`, grazing vs head-on, near vs far, discontinuities, point of view.
#include <cstdlib>

#include "render/render_support.h"
#include "texel/render/view_math.h"

using namespace texel;
using namespace texel::test;
using render::Compositor;
using render::Mode;

namespace {

const Eigen::Vector3i kRed(200, 40, 40), kBlue(40, 60, 210), kGreen(40, 190, 60);

Scene floor_scene() {
  Scene s;
  s.rects.push_back(Rect{2, 0.0, {-1.5, -1.5}, {1.5, 1.5}});
  return s;
}

struct Counts {
  int a = 0, b = 0, other = 0, covered = 0;
};

// Counts A- and B-coloured pixels inside the central window of the image.
Counts count(const ImageU8& img, const Eigen::Vector3i& a, const Eigen::Vector3i& b, int margin) {
  Counts c;
  for (int y = margin; y < img.h - margin; ++y)
    for (int x = margin; x < img.w - margin; ++x) {
      if (img.at(x, y, 3) < 255) continue;
      ++c.covered;
      if (near_color(img, x, y, a)) ++c.a;
      else if (near_color(img, x, y, b)) ++c.b;
      else ++c.other;
    }
  return c;
}

// Two scans of the same floor, A head-on from above, B from 35 deg off; the view is A's.
TexelModel two_scan_floor(double noise) {
  CameraSpec spec{80, 60, 70, noise, 11};
  const Mat4d pa = look_at({0, 0, 2}, {0, 0, 0});
  const Mat4d pb = look_at({2 * std::sin(35 * kDeg), 0, 2 * std::cos(35 * kDeg)}, {0, 0, 0});
  TexelImage a = scan_scene(floor_scene(), pa, spec, &kRed);
  spec.seed = 12;
  TexelImage b = scan_scene(floor_scene(), pb, spec, &kBlue);
  return make_model({std::move(a), std::move(b)});
}

}  // namespace

TEST(Ranking, DefaultInterleavesBestShowsTheReliableScan) {
  const TexelModel m = two_scan_floor(0.004);
  const CameraView v = make_view(look_at({0.2, 0, 1.8}, {0, 0, 0}), 96, 72, 80);
  const auto def = render_with(m, v, Mode::Default);
  const Counts cd = count(def.rgba, kRed, kBlue, 8);
  const double mixed = double(std::min(cd.a, cd.b)) / std::max(1, cd.covered);
  std::printf("default: %d red (A), %d blue (B), %d other of %d covered; minority share %.1f %%\n", cd.a, cd.b,
              cd.other, cd.covered, 100 * mixed);
  EXPECT_GT(mixed, 0.05) << "noisy overlapping scans should z-fight in default mode";
  for (Compositor c : {Compositor::Projective, Compositor::Passes}) {
    const auto best = render_with(m, v, Mode::Best, c);
    const Counts cb = count(best.rgba, kRed, kBlue, 8);
    std::printf("best (%s): %d red, %d blue, %d other of %d\n", render::to_string(c), cb.a, cb.b, cb.other, cb.covered);
    EXPECT_EQ(cb.b, 0);
    EXPECT_EQ(cb.other, 0);
    EXPECT_EQ(cb.a, cb.covered);
    EXPECT_GT(cb.covered, 60 * 50);
  }
}

TEST(Ranking, GrazingLosesToHeadOn) {
  // A head-on, B at 75 deg from the normal, same distance; the viewer on the bisector so that
  // point-of-view confidence is equal and normal accuracy decides.
  CameraSpec spec{80, 60, 70, 0.0, 3};
  const Mat4d pa = look_at({0, 0, 2}, {0, 0, 0});
  const Mat4d pb = look_at({2 * std::sin(75 * kDeg), 0, 2 * std::cos(75 * kDeg)}, {0, 0, 0});
  const TexelModel m = make_model({scan_scene(floor_scene(), pb, spec, &kBlue), scan_scene(floor_scene(), pa, spec, &kRed)});
  const Vec3d e(2 * std::sin(37.5 * kDeg), 0, 2 * std::cos(37.5 * kDeg));
  const CameraView v = make_view(look_at(e, {0, 0, 0}), 64, 48, 120);
  const auto best = render_with(m, v, Mode::Best);
  const Counts c = count(best.rgba, kRed, kBlue, 12);
  std::printf("best: %d head-on, %d grazing, %d other of %d\n", c.a, c.b, c.other, c.covered);
  EXPECT_EQ(c.a, c.covered);
  EXPECT_GT(c.covered, 30 * 20);
  // Blend mixes in linear light: at 75 deg a_n = cos 75 (1 - smoothstep(.., 75 deg)) = 0.13 and a_p
  // is equal, so the grazing scan's share is 0.13 / 1.13 = 0.115 (more on the far side, where
  // its angle grows past 75 deg: less). Read the share off the red channel.
  const auto blend = render_with(m, v, Mode::Blend);
  const float red = render::srgb_to_linear(kRed.cast<float>() / 255)[0];
  const float blue = render::srgb_to_linear(kBlue.cast<float>() / 255)[0];
  int n = 0;
  double sum = 0, lo = 1, hi = 0;
  for (int y = 12; y < blend.rgba.h - 12; ++y)
    for (int x = 12; x < blend.rgba.w - 12; ++x) {
      if (blend.rgba.at(x, y, 3) < 255) continue;
      const float lin = render::srgb_to_linear(Eigen::Vector3f(blend.rgba.at(x, y, 0) / 255.f, 0, 0))[0];
      const double share = (red - lin) / (red - blue);
      sum += share;
      lo = std::min(lo, share);
      hi = std::max(hi, share);
      ++n;
    }
  ASSERT_GT(n, 30 * 20);
  std::printf("blend: grazing share mean %.3f (min %.3f, max %.3f) over %d px\n", sum / n, lo, hi, n);
  EXPECT_GT(sum / n, 0.03);   // it blends ...
  EXPECT_LT(sum / n, 0.16);   // ... with the weights of DESIGN 4
  EXPECT_LT(hi, 0.25);
}

TEST(Ranking, NearBeatsFar) {
  // Both head-on along the same axis; the viewer between them: a_n, a_p equal, a_r decides.
  const Mat4d near_pose = look_at({0, 0, 1.0}, {0, 0, 0});
  const Mat4d far_pose = look_at({0, 0, 4.0}, {0, 0, 0});
  const TexelModel m = make_model({scan_scene(floor_scene(), far_pose, {80, 60, 70, 0, 1}, &kBlue),
                                   scan_scene(floor_scene(), near_pose, {80, 60, 70, 0, 2}, &kRed)});
  const CameraView v = make_view(look_at({0, 0, 2.5}, {0, 0, 0}), 64, 48, 200);
  const auto r = render_with(m, v, Mode::Best);
  const Counts c = count(r.rgba, kRed, kBlue, 4);
  std::printf("best: %d near, %d far, %d other of %d\n", c.a, c.b, c.other, c.covered);
  EXPECT_EQ(c.a, c.covered);
  EXPECT_GT(c.covered, 50 * 38);
}

TEST(Ranking, TheDepthIsTheShownSurfacesNotTheFrontOne) {
  // The far scan sees the floor 1 cm nearer the viewer than the near scan does (within tau): it is
  // the front, and it loses to the near scan (range confidence). best's depth is the winner's and
  // blend's the weighted mean, mostly the near scan's; default keeps the nearest (DESIGN.md §4
  // "Depth"). Every compositor; with grids of two sizes (two groups) passes ranks its layers into
  // the accumulation target instead of in its one composite pass.
  Scene raised = floor_scene();
  raised.rects[0].offset = 0.01;
  const CameraView v = make_view(look_at({0, 0, 2.5}, {0, 0, 0}), 64, 48, 200);
  // The mean z-depth over the central pixels (all covered by both scans).
  auto mean_depth = [](const render::RenderResult& res) {
    double sum = 0;
    int n = 0;
    for (int y = 8; y < res.depth.h - 8; ++y)
      for (int x = 8; x < res.depth.w - 8; ++x) {
        EXPECT_EQ(res.rgba.at(x, y, 3), 255);
        sum += res.depth.at(x, y, 0);
        ++n;
      }
    return sum / n;
  };
  for (const CameraSpec near_spec : {CameraSpec{80, 60, 70, 0, 2}, CameraSpec{96, 72, 84, 0, 2}}) {
    const TexelModel m = make_model({scan_scene(raised, look_at({0, 0, 4.0}, {0, 0, 0}), {80, 60, 70, 0, 1}, &kBlue),
                                     scan_scene(floor_scene(), look_at({0, 0, 1.0}, {0, 0, 0}), near_spec, &kRed)});
    render::Renderer r(gl(), m);
    std::printf("near scan %dx%d:\n", near_spec.w, near_spec.h);
    render::RenderOptions o;
    o.mode = Mode::Default;
    const double front = mean_depth(r.render(v, o));
    std::printf("  default: mean depth %.5f m (the front: 2.49)\n", front);
    EXPECT_NEAR(front, 2.49, 5e-4);
    for (Compositor c : {Compositor::Passes, Compositor::Projective, Compositor::Lists}) {
      o.compositor = c;
      for (Mode mode : {Mode::Best, Mode::Blend}) {
        o.mode = mode;
        const render::RenderResult res = r.render(v, o);
        const double d = mean_depth(res);
        std::printf("  %s (%s): mean depth %.5f m\n", render::to_string(mode), render::to_string(c), d);
        EXPECT_EQ(count(res.rgba, kRed, kBlue, 8).b, 0) << "the near scan shows";
        if (mode == Mode::Best) EXPECT_NEAR(d, 2.5, 5e-4);
        else {
          EXPECT_GT(d, 2.497);  // mostly the near scan's (a_r of the far one is about a quarter)
          EXPECT_LT(d, 2.5 + 1e-4);
        }
      }
    }
  }
}

TEST(Ranking, PointOfViewFlipsTheWinner) {
  CameraSpec spec{80, 60, 70, 0.002, 5};
  const Vec3d ea(-2 * std::sin(30 * kDeg), 0, 2 * std::cos(30 * kDeg)), eb(2 * std::sin(30 * kDeg), 0, 2 * std::cos(30 * kDeg));
  const TexelModel m = make_model({scan_scene(floor_scene(), look_at(ea, {0, 0, 0}), spec, &kRed),
                                   scan_scene(floor_scene(), look_at(eb, {0, 0, 0}), spec, &kBlue)});
  for (int which = 0; which < 2; ++which) {
    const CameraView v = make_view(look_at(which ? eb : ea, {0, 0, 0}), 64, 48, 150);
    const auto r = render_with(m, v, Mode::Best);
    const Counts c = count(r.rgba, kRed, kBlue, 4);
    std::printf("viewer at %s: %d A, %d B of %d\n", which ? "B" : "A", c.a, c.b, c.covered);
    EXPECT_EQ(which ? c.b : c.a, c.covered);
  }
}

TEST(Ranking, StretchedTrianglesAreDroppedAndAnotherScanFillsTheHole) {
  // A step: a raised slab (z = 0.5, x < 0) over a floor (z = 0, x > 0) with the wall between.
  Scene s;
  s.rects.push_back(Rect{2, 0.5, {-1.5, -1.0}, {0.0, 1.0}});  // slab top
  s.rects.push_back(Rect{2, 0.0, {0.0, -1.0}, {1.5, 1.0}});   // floor
  s.rects.push_back(Rect{0, 0.0, {-1.0, 0.0}, {1.0, 0.5}});   // wall, in (y, z)
  // A looks straight down from above the slab: the wall faces away from it and the slab's edge
  // hides the floor next to the wall, so its mesh would stretch triangles from the slab's edge
  // down to the floor (0.5 m over one sample: rho ~ 7.7 > 6).
  CameraSpec spec{80, 60, 60, 0, 1};
  TexelImage a = scan_scene(s, look_at({-0.3, 0, 3.0}, {-0.3, 0, 0}), spec, &kRed);
  // B faces the wall.
  TexelImage b = scan_scene(s, look_at({3.0, 0, 0.25}, {0, 0, 0.25}, Vec3d(0, 0, 1)), spec, &kGreen);
  const CameraView v = make_view(look_at({2.0, 0, 2.0}, {0, 0, 0.25}, Vec3d(0, 0, 1)), 64, 64, 90);
  // Pixels where the wall is: ray-cast the scene from the view.
  std::vector<std::pair<int, int>> wall;
  const Vec3d eye = v.world_from_camera.block<3, 1>(0, 3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const Vec3d d = (v.world_from_camera.block<3, 3>(0, 0) * v.intrinsics.ray(x + 0.5, y + 0.5)).normalized();
      const double t = -eye.x() / d.x();
      const Vec3d p = eye + t * d;
      if (t > 0 && std::abs(p.y()) < 0.8 && p.z() > 0.08 && p.z() < 0.42) wall.emplace_back(x, y);
    }
  ASSERT_GT(wall.size(), 100u);
  const TexelModel only_a = make_model({a});
  const auto ra = render_with(only_a, v, Mode::Default);
  int open = 0;
  for (auto [x, y] : wall) open += ra.rgba.at(x, y, 3) == 0;
  std::printf("A alone: %d of %zu wall pixels uncovered (stretched triangles not drawn)\n", open, wall.size());
  EXPECT_EQ(open, static_cast<int>(wall.size()));
  const TexelModel both = make_model({a, b});
  for (Mode mode : {Mode::Default, Mode::Best, Mode::Blend}) {
    const auto r = render_with(both, v, mode);
    int green = 0;
    for (auto [x, y] : wall) {
      const bool ok = near_color(r.rgba, x, y, kGreen);
      green += ok;
      if (!ok && std::getenv("TEXEL_TEST_VERBOSE"))
        std::printf("  %d,%d: %d %d %d %d\n", x, y, r.rgba.at(x, y, 0), r.rgba.at(x, y, 1), r.rgba.at(x, y, 2), r.rgba.at(x, y, 3));
    }
    std::printf("A + B %s: %d of %zu wall pixels from B\n", render::to_string(mode), green, wall.size());
    EXPECT_EQ(green, static_cast<int>(wall.size()));
  }
}

TEST(Ranking, ASkirtAnotherScanSeesThroughIsNotDrawnUnlessThatScanIsExcluded) {
  // A slab (z = 0.35, x < 0) over a floor with nothing between them. A looks down from above the
  // slab: its mesh hangs a skirt from the slab's edge down to the floor (rho about 4: kept by the
  // discontinuity test alone). B, on the floor's side and lower, looks under the edge at the floor
  // behind the skirt, so the skirt is free space.
  Scene s;
  s.rects.push_back(Rect{2, 0.35, {-1.5, -1.0}, {0.0, 1.0}});  // slab
  s.rects.push_back(Rect{2, 0.0, {-3.0, -3.0}, {1.5, 3.0}});   // floor
  CameraSpec spec{80, 60, 60, 0, 1};
  TexelImage a = scan_scene(s, look_at({-0.3, 0, 3.0}, {-0.3, 0, 0}), spec, &kRed);
  TexelImage b = scan_scene(s, look_at({2.0, 0, 0.6}, {-0.5, 0, 0}, Vec3d(0, 0, 1)), spec, &kGreen);
  const CameraView v = make_view(look_at({2.0, 0, 1.2}, {-0.2, 0, 0.1}, Vec3d(0, 0, 1)), 64, 64, 70);
  const TexelModel only_a = make_model({a});
  const TexelModel both = make_model({a, b});
  const auto ra = render_with(only_a, v, Mode::Best);
  // Pixels whose ray meets the floor under the slab (x < 0) before anything else: A cannot see
  // that floor, so where A alone covers them, it is its skirt.
  const Vec3d eye = v.world_from_camera.block<3, 1>(0, 3);
  std::vector<std::pair<int, int>> skirt;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const Vec3d d = (v.world_from_camera.block<3, 3>(0, 0) * v.intrinsics.ray(x + 0.5, y + 0.5)).normalized();
      const double t_slab = (0.35 - eye.z()) / d.z(), t_floor = -eye.z() / d.z();
      const Vec3d ps = eye + t_slab * d, pf = eye + t_floor * d;
      const bool hits_slab = t_slab > 0 && ps.x() < 0 && std::abs(ps.y()) < 1.0;
      if (!hits_slab && t_floor > 0 && pf.x() < -0.05 && std::abs(pf.y()) < 0.8 && ra.rgba.at(x, y, 3) == 255)
        skirt.emplace_back(x, y);
    }
  std::printf("A alone: its skirt covers %zu pixels of the floor under the slab\n", skirt.size());
  ASSERT_GT(skirt.size(), 40u);
  for (Mode mode : {Mode::Best, Mode::Blend, Mode::Default}) {
    const auto r = render_with(both, v, mode);
    int red = 0;
    for (auto [x, y] : skirt) red += r.rgba.at(x, y, 3) == 255 && near_color(r.rgba, x, y, kRed, 40);
    std::printf("A + B %s: %d of them still show A\n", render::to_string(mode), red);
    EXPECT_EQ(red, 0) << render::to_string(mode);
  }
  // With B excluded, B's free space does not count either: the image is A's alone, skirt included.
  const auto rx = render_with(both, v, Mode::Best, render::Compositor::Projective, 1, {1});
  EXPECT_EQ(max_abs_diff(rx.rgba, ra.rgba), 0);
}

// A texel needs a colour: samples whose points project outside their colour image (a depth grid
// wider than the camera's field, as KITTI's lidar margin or a barrel lens's rectangular ladar grid
// gives) are not drawn, so another scan shows there instead of the image's border colour smeared
// over them (once a 5 dB loss in best under barrel distortion, DESIGN.md §3).
TEST(Ranking, SamplesOutsideTheirColourImageAreNotDrawn) {
  CameraSpec spec{64, 48, 60, 0, 1};
  const Mat4d pose = look_at({0, 0, 2}, {0, 0, 0});
  TexelImage a = scan_scene(floor_scene(), pose, spec, &kRed);
  // A's colour image is the left half of its field: the right half of its grid has no colour.
  ImageU8 left(spec.w / 2, spec.h, 3);
  for (int y = 0; y < spec.h; ++y)
    for (int x = 0; x < left.w; ++x)
      for (int c = 0; c < 3; ++c) left.at(x, y, c) = a.color.at(x, y, c);
  a.color = left;
  a.color_intrinsics.w = left.w;  // cx stays at the old centre: the new image's right edge
  a.finalize();
  TexelImage b = scan_scene(floor_scene(), look_at({0.3, 0, 2}, {0.3, 0, 0}), spec, &kBlue);
  const CameraView v = make_view(pose, spec.w, spec.h, spec.f);
  const auto alone = render_with(make_model({a}), v, Mode::Default);
  int left_covered = 0, right_covered = 0;
  for (int y = 4; y < spec.h - 4; ++y) {
    for (int x = 4; x < spec.w / 2 - 2; ++x) left_covered += alone.rgba.at(x, y, 3) == 255 && near_color(alone.rgba, x, y, kRed);
    for (int x = spec.w / 2 + 2; x < spec.w - 4; ++x) right_covered += alone.rgba.at(x, y, 3) > 0;
  }
  const int rows = spec.h - 8, half = spec.w / 2 - 6;
  std::printf("A alone: %d of %d left-half pixels red, %d of %d right-half pixels covered\n", left_covered, rows * half,
              right_covered, rows * half);
  EXPECT_EQ(left_covered, rows * half);
  EXPECT_EQ(right_covered, 0);
  const TexelModel both = make_model({a, b});
  for (Mode mode : {Mode::Default, Mode::Best, Mode::Blend}) {
    const auto r = render_with(both, v, mode, Compositor::Passes);
    int blue = 0, red_left = 0;
    for (int y = 4; y < spec.h - 4; ++y) {
      for (int x = spec.w / 2 + 2; x < spec.w - 4; ++x) blue += near_color(r.rgba, x, y, kBlue);
      if (mode == Mode::Best)
        for (int x = 4; x < spec.w / 2 - 2; ++x) red_left += near_color(r.rgba, x, y, kRed);
    }
    std::printf("A + B %s: %d of %d right-half pixels from B\n", render::to_string(mode), blue, rows * half);
    EXPECT_EQ(blue, rows * half) << render::to_string(mode);
    if (mode == Mode::Best) {
      EXPECT_EQ(red_left, rows * half);  // A is head-on there and keeps it
    }
  }
}
