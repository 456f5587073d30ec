// Issue 7 without GL: the level-of-detail pyramid (model/lod.h) and per-view scan selection
// (render/scan_select.h): frustum and back-facing culling, LOD levels, top-K.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "render/scenes.h"
#include "texel/model/lod.h"
#include "texel/model/tessellate.h"
#include "texel/render/renderer.h"
#include "texel/render/scan_select.h"

using namespace texel;
using namespace texel::test;

namespace {

// A plane at z = 0 with a raised square (a 0.8 m depth step), seen from above.
TexelImage step_scan(int w = 96, int h = 72) {
  Scene s;
  s.rects.push_back(Rect{2, 0.0, {-2, -2}, {2, 2}, {200, 40, 40}, {40, 40, 200}, 0.2});
  s.rects.push_back(Rect{2, 0.8, {-0.5, -0.5}, {0.5, 0.5}, {40, 200, 40}, {40, 200, 40}, 0.2});
  return scan_scene(s, look_at({0.1, 0.05, 3}, {0, 0, 0}, Vec3d(0, 1, 0)), {w, h, 70, 0, 1});
}

render::ScanBounds bounds_of(const TexelImage& s) {
  return render::scan_bounds(s, estimate_normals(s), lod_level_count(s.grid.w, s.grid.h));
}

}  // namespace

TEST(Lod, LevelZeroIsTheFullTessellation) {
  const TexelImage s = step_scan();
  std::vector<uint32_t> idx;
  std::vector<float> a_t;
  surviving_triangles(s, idx, a_t);
  const auto levels = build_lod(s);
  for (const auto& lv : levels) std::printf("level step %d: %zu triangles, %zu seams\n", lv.step, lv.a_t.size(), lv.seam_triangles);
  ASSERT_GE(levels.size(), 3u);
  EXPECT_EQ(levels[0].indices, idx);
  EXPECT_EQ(levels[0].a_t, a_t);
  EXPECT_LT(levels[2].a_t.size() * 4, levels[0].a_t.size());
  for (size_t L = 1; L < levels.size(); ++L) {
    EXPECT_EQ(levels[L].w, (s.grid.w - 1) / (1 << L) + 1);
    EXPECT_EQ(levels[L].step, 1 << L);
    EXPECT_LE(levels[L].indices.size(), levels[L - 1].indices.size());
    EXPECT_EQ(levels[L].indices.size(), 3 * levels[L].a_t.size());
  }
}

TEST(Lod, CoarseCellsOverADepthJumpStayHoles) {
  const TexelImage s = step_scan();
  const auto levels = build_lod(s);
  for (size_t L = 1; L < levels.size(); ++L) {
    const LodLevel& lv = levels[L];
    // No drawn coarse triangle spans the 0.4 m step: its corners lie on one of the two planes.
    size_t drawn = 0;
    for (size_t t = 0; t < lv.indices.size(); t += 3) {
      double lo = 1e9, hi = -1e9;
      for (int j = 0; j < 3; ++j) {
        const uint32_t i = lv.indices[t + j];
        const int u = static_cast<int>(i % s.grid.w), v = static_cast<int>(i / s.grid.w);
        const double z = s.point_world(u, v).z();
        lo = std::min(lo, z);
        hi = std::max(hi, z);
      }
      EXPECT_LT(hi - lo, 0.01) << "level " << L << " triangle " << t / 3 << " bridges the step";
      ++drawn;
    }
    if (lv.w >= 8) {
      EXPECT_GT(drawn, 0u) << "level " << L;
    }
    // A coarse cell is drawn only where its four children were whole.
    const LodLevel& fine = levels[L - 1];
    for (int v = 0; v + 1 < lv.h; ++v)
      for (int u = 0; u + 1 < lv.w; ++u) {
        const uint16_t cell = lv.cells[static_cast<size_t>(v) * lv.w + u];
        if ((cell & 3) == 0) continue;
        for (int dv = 0; dv < 2; ++dv)
          for (int du = 0; du < 2; ++du) {
            const size_t k = static_cast<size_t>(2 * v + dv) * fine.w + 2 * u + du;
            EXPECT_EQ(fine.cells[k] & 3, 3);
            // A coarse cell is never more reliable than the triangles beneath it.
            EXPECT_LE(cell_child_a_t(cell), fine.cell_min_a_t[k] + 1e-4f);
          }
      }
  }
}

TEST(ScanSelect, CullsScansOutsideTheFrustumAndBehindTheEye) {
  const TexelImage s = step_scan();
  const std::vector<render::ScanBounds> b{bounds_of(s)};
  render::RenderOptions o;
  // Looking at the scene: drawn. Looking away from it: culled.
  const CameraView at = make_view(look_at({0, 0, 3}, {0, 0, 0}, Vec3d(0, 1, 0)), 64, 48, 60);
  const CameraView away = make_view(look_at({0, 0, 3}, {0, 0, 6}, Vec3d(0, 1, 0)), 64, 48, 60);
  const CameraView aside = make_view(look_at({0, 0, 3}, {10, 0, 3}, Vec3d(0, 1, 0)), 64, 48, 60);
  EXPECT_TRUE(render::select_scans(b, at, o, true)[0].drawn);
  for (const CameraView* v : {&away, &aside}) {
    const auto c = render::select_scans(b, *v, o, true)[0];
    EXPECT_FALSE(c.drawn);
    EXPECT_EQ(c.why, render::ScanChoice::Why::OutsideFrustum);
  }
}

TEST(ScanSelect, CullsBackFacingScansOnlyWhenCompositing) {
  // A flat plane scanned from +z; its normals all face +z. From below it is back-facing.
  Scene sc;
  sc.rects.push_back(Rect{2, 0.0, {-1, -1}, {1, 1}});
  const TexelImage s = scan_scene(sc, look_at({0, 0, 2}, {0, 0, 0}, Vec3d(0, 1, 0)), {64, 48, 40, 0, 1});
  const std::vector<render::ScanBounds> b{bounds_of(s)};
  EXPECT_LT(b[0].cone_angle, 0.05);
  render::RenderOptions o;
  const CameraView below = make_view(look_at({0.2, 0.1, -3}, {0, 0, 0}, Vec3d(0, 1, 0)), 64, 48, 60);
  const auto composite = render::select_scans(b, below, o, true)[0];
  EXPECT_FALSE(composite.drawn);
  EXPECT_EQ(composite.why, render::ScanChoice::Why::BackFacing);
  EXPECT_TRUE(render::select_scans(b, below, o, false)[0].drawn);  // the default mode shows back faces
  // Grazing but in front: drawn.
  const CameraView grazing = make_view(look_at({3, 0, 0.3}, {0, 0, 0}, Vec3d(0, 0, 1)), 64, 48, 60);
  EXPECT_TRUE(render::select_scans(b, grazing, o, true)[0].drawn);
}

TEST(ScanSelect, LevelGrowsWithDistanceAndRespectsLodPixels) {
  const TexelImage s = step_scan(256, 192);
  const std::vector<render::ScanBounds> b{bounds_of(s)};
  render::RenderOptions o;
  o.lod_min_triangles = 0;  // the pixel rule alone (a scan this small is drawn whole by default)
  int previous = -1;
  for (double dist : {3.0, 12.0, 48.0}) {
    const CameraView v = make_view(look_at({0, 0, dist}, {0, 0, 0}, Vec3d(0, 1, 0)), 256, 192, 70);
    const int level = render::select_scans(b, v, o, true)[0].level;
    EXPECT_GT(level, previous) << "at " << dist << " m";
    previous = level;
  }
  // Seen as the scan itself (cells of about one pixel), level 0; with lod off always 0.
  const CameraView own = make_view(look_at({0.1, 0.05, 3}, {0, 0, 0}, Vec3d(0, 1, 0)), 256, 192, 70);
  EXPECT_EQ(render::select_scans(b, own, o, true)[0].level, 0);
  // Non-square pixels (sweep 26): a cell spans more pixels across with fl_x = 4 fl_y, so the level
  // is the one of a camera with fl_y = fl_x, not of fl_y alone.
  CameraView wide = make_view(look_at({0, 0, 12}, {0, 0, 0}, Vec3d(0, 1, 0)), 256, 192, 70);
  const int square = render::select_scans(b, wide, o, true)[0].level;
  wide.intrinsics.fy /= 4;
  EXPECT_EQ(render::select_scans(b, wide, o, true)[0].level, square);
  o.lod = false;
  const CameraView far = make_view(look_at({0, 0, 48}, {0, 0, 0}, Vec3d(0, 1, 0)), 256, 192, 70);
  EXPECT_EQ(render::select_scans(b, far, o, true)[0].level, 0);
}

// A frame whose drawn scans hold at most lod_min_triangles triangles at full resolution draws
// level 0 (too few to be worth coarsening: the Avocado at 80x60 was 32 dB from full resolution);
// the count is the frame's, over the scans it draws.
TEST(ScanSelect, AFrameOfFewTrianglesIsDrawnAtFullResolution) {
  const TexelImage s = step_scan(256, 192);
  const std::vector<render::ScanBounds> one{bounds_of(s)}, two{bounds_of(s), bounds_of(s)};
  const size_t n = one[0].full_triangles;
  EXPECT_GE(n, build_lod(s)[0].indices.size() / 3);  // at most two per cell, none left out
  EXPECT_LE(n, size_t(2) * 255 * 191);
  EXPECT_LE(n, render::RenderOptions{}.lod_min_triangles);
  const CameraView far = make_view(look_at({0, 0, 48}, {0, 0, 0}, Vec3d(0, 1, 0)), 256, 192, 70);
  render::RenderOptions o;
  o.lod_min_triangles = n;
  EXPECT_EQ(render::select_scans(one, far, o, true)[0].level, 0);
  const auto both = render::select_scans(two, far, o, true);
  EXPECT_GT(both[0].level, 0);
  EXPECT_EQ(both[0].level, both[1].level);
  o.exclude_scans = {1};  // one drawn again: under the floor
  EXPECT_EQ(render::select_scans(two, far, o, true)[0].level, 0);
  o.exclude_scans.clear();
  o.lod_min_triangles = n - 1;
  EXPECT_GT(render::select_scans(one, far, o, true)[0].level, 0);
  // The default floor keeps a scan of this size whole.
  EXPECT_EQ(render::select_scans(one, far, render::RenderOptions{}, true)[0].level, 0);
}

TEST(ScanSelect, TopKKeepsTheScansNearestInDirection) {
  // Eight scans on a ring around a box, all looking at its centre; the viewer stands beside
  // scan 5, a little further out.
  Scene sc;
  sc.rects.push_back(Rect{2, 0.0, {-3, -3}, {3, 3}});
  sc.rects.push_back(Rect{0, 0.5, {-0.5, 0}, {0.5, 1}, {40, 200, 40}, {40, 200, 40}});
  sc.rects.push_back(Rect{0, -0.5, {-0.5, 0}, {0.5, 1}, {40, 200, 40}, {40, 200, 40}});
  sc.rects.push_back(Rect{1, 0.5, {-0.5, 0}, {0.5, 1}, {40, 40, 200}, {40, 40, 200}});
  sc.rects.push_back(Rect{1, -0.5, {-0.5, 0}, {0.5, 1}, {40, 40, 200}, {40, 40, 200}});
  std::vector<render::ScanBounds> b;
  const double kPi = 3.14159265358979323846;
  for (int i = 0; i < 8; ++i) {
    const double a = 2 * kPi * i / 8;
    const Vec3d eye(3 * std::cos(a), 3 * std::sin(a), 1.5);
    b.push_back(bounds_of(scan_scene(sc, look_at(eye, {0, 0, 0.4}, Vec3d(0, 0, 1)), {64, 48, 50, 0, 1})));
  }
  const double a5 = 2 * kPi * 5 / 8 + 0.1;
  const CameraView v =
      make_view(look_at({3.5 * std::cos(a5), 3.5 * std::sin(a5), 1.6}, {0, 0, 0.4}, Vec3d(0, 0, 1)), 64, 48, 50);
  render::RenderOptions o;
  o.max_scans = 1;
  auto c = render::select_scans(b, v, o, true);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(c[i].drawn, i == 5) << "scan " << i << " score " << c[i].score;
  o.max_scans = 3;
  c = render::select_scans(b, v, o, true);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(c[i].drawn, i == 4 || i == 5 || i == 6) << "scan " << i;
  EXPECT_EQ(c[0].why, render::ScanChoice::Why::NotTopK);
  o.max_scans = 0;
  c = render::select_scans(b, v, o, true);
  EXPECT_EQ(std::count_if(c.begin(), c.end(), [](const auto& x) { return x.drawn; }), 8 - 0);
}

// What a scan serves counts, not only how well it sees what it sees: a scan beside the eye that
// fills the view outranks one from nearly the eye's direction that sees only a corner of it (a
// 20-scan synth kept such a scan at K = 1: 8.7 dB, against 14.4 dB for the one beside the eye).
TEST(ScanSelect, TopKPrefersTheScanThatServesTheView) {
  Scene sc;
  sc.rects.push_back(Rect{2, 0.0, {-2, -2}, {2, 2}});
  const Vec3d eye(0, -0.3, 2.5);
  const CameraView v = make_view(look_at(eye, {0, 0, 0}, Vec3d(0, 1, 0)), 64, 48, 50);
  std::vector<render::ScanBounds> b;
  // 0: 15 degrees off the eye's direction at the same distance, seeing the whole view.
  b.push_back(bounds_of(scan_scene(sc, look_at({0.65, -0.3, 2.4}, {0, 0, 0}, Vec3d(0, 1, 0)), {64, 48, 50, 0, 1})));
  // 1: close to the eye's direction but aimed at a corner, with a narrow field of view.
  b.push_back(bounds_of(scan_scene(sc, look_at({0.05, -0.3, 2.5}, {1.3, 0.9, 0}, Vec3d(0, 1, 0)), {64, 48, 200, 0, 2})));
  render::RenderOptions o;
  o.max_scans = 1;
  const auto c = render::select_scans(b, v, o, true);
  EXPECT_TRUE(c[0].drawn) << "scores " << c[0].score << " vs " << c[1].score;
  EXPECT_FALSE(c[1].drawn);
  EXPECT_GT(c[0].score, 2 * c[1].score);
}
