// Issue 7 on the GPU: the lists compositor agrees with the others and reports overflow; xray
// composites every fragment; LOD keeps what is visible (PSNR >= 38 dB against full resolution)
// while drawing fewer triangles; --max-scans draws only the chosen scans.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "render/render_support.h"
#include "texel/core/error.h"
#include "texel/io/dataset.h"
#include "texel/model/boundary.h"
#include "texel/model/lod.h"
#include "texel/render/gpu_report.h"
#include "texel/render/gpu_scans.h"
#include "texel/render/fragment_lists.h"
#include "texel/render/frame.h"
#include "texel/render/view_select.h"

using namespace texel;
using namespace texel::test;
using render::Compositor;
using render::Mode;

namespace {

std::vector<uint8_t> union_mask(const ImageU8& a, const ImageU8& b, size_t* covered = nullptr) {
  std::vector<uint8_t> m(static_cast<size_t>(a.w) * a.h);
  size_t n = 0;
  for (int y = 0; y < a.h; ++y)
    for (int x = 0; x < a.w; ++x) {
      const bool c = a.at(x, y, 3) > 0 || b.at(x, y, 3) > 0;
      m[static_cast<size_t>(y) * a.w + x] = c;
      n += c;
    }
  if (covered) *covered = n;
  return m;
}

render::RenderResult render_opts(const TexelModel& m, const CameraView& v, const render::RenderOptions& o,
                                 render::FrameStats* stats = nullptr) {
  render::Renderer r(gl(), m);
  auto out = r.render(v, o);
  if (stats) *stats = r.last_frame();
  return out;
}

// PSNR of the images composited over black (premultiplied RGB), over pixels either covers: a
// silhouette that moves by a fraction of a pixel costs what it costs on screen.
double psnr_composited(const ImageU8& a, const ImageU8& b) {
  double se = 0;
  size_t n = 0;
  for (int y = 0; y < a.h; ++y)
    for (int x = 0; x < a.w; ++x) {
      if (a.at(x, y, 3) == 0 && b.at(x, y, 3) == 0) continue;
      for (int c = 0; c < 3; ++c) {
        const double d = a.at(x, y, c) * a.at(x, y, 3) / 255.0 - b.at(x, y, c) * b.at(x, y, 3) / 255.0;
        se += d * d;
      }
      n += 3;
    }
  return n == 0 || se == 0 ? 99.0 : 10 * std::log10(255.0 * 255.0 * n / se);
}

TexelModel first_scans(const TexelModel& m, size_t n) {
  TexelModel out = m;
  if (out.scans.size() > n) out.scans.resize(n);
  out.finalize();
  return out;
}

// Two planes, each seen by its own scan: red at z = 0.5 in front of blue at z = 0 (seen from +z).
TexelModel two_layers() {
  Scene front, back;
  front.rects.push_back(Rect{2, 0.5, {-0.6, -0.6}, {0.6, 0.6}, {220, 30, 30}, {220, 30, 30}});
  back.rects.push_back(Rect{2, 0.0, {-1.5, -1.5}, {1.5, 1.5}, {30, 30, 220}, {30, 30, 220}});
  std::vector<TexelImage> scans;
  scans.push_back(scan_scene(front, look_at({0.05, 0.02, 3}, {0, 0, 0}, Vec3d(0, 1, 0)), {96, 72, 60, 0, 1}));
  scans.push_back(scan_scene(back, look_at({-0.05, 0.03, 3}, {0, 0, 0}, Vec3d(0, 1, 0)), {96, 72, 60, 0, 2}));
  return make_model(std::move(scans));
}

double srgb_to_lin(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
double lin_to_srgb(double c) { return c <= 0.0031308 ? c * 12.92 : 1.055 * std::pow(c, 1 / 2.4) - 0.055; }

}  // namespace

TEST(Lists, AgreeWithPassesOnSampleDatasets) {
  for (const char* name : {"7scenes-redkitchen-20", "open3d-icl-livingroom-5", "stanford-bunny-range"}) {
    TexelModel m = first_scans(load_dataset(data_dir() / name), 5);
    const CameraView v = render::resize_view(m.scan_view(m.scans.size() / 2), 160, 120);
    for (Mode mode : {Mode::Best, Mode::Blend}) {
      render::RenderOptions o;
      o.mode = mode;
      o.compositor = Compositor::Passes;
      const auto passes = render_opts(m, v, o);
      o.compositor = Compositor::Lists;
      render::FrameStats st;
      const auto lists = render_opts(m, v, o, &st);
      size_t covered = 0;
      const auto mask = union_mask(passes.rgba, lists.rgba, &covered);
      const double db = psnr_rgb(passes.rgba, lists.rgba, &mask);
      std::printf("%s %s: lists vs passes %.2f dB over %zu px; %zu nodes (%.1f per supersample, max %zu), %zu bytes\n",
                  name, render::to_string(mode), db, covered, st.list_nodes,
                  double(st.list_nodes) / (160.0 * 120 * 4), st.list_max_fragments, st.list_bytes);
      EXPECT_GE(db, 40.0) << name << " " << render::to_string(mode);
      EXPECT_GT(covered, mask.size() / 20);
      EXPECT_GT(st.list_nodes, 0u);
      EXPECT_EQ(st.pixels_truncated, 0u);
    }
  }
}

TEST(Lists, GrowWhenAFrameNeedsMoreNodesAndFailClearlyOverBudget) {
  // Twelve scans of one plane: twelve fragments per supersample, three times the first guess.
  Scene s;
  s.rects.push_back(Rect{2, 0.0, {-1, -1}, {1, 1}, {200, 120, 40}, {40, 120, 200}, 0.25});
  std::vector<TexelImage> scans;
  for (int i = 0; i < 12; ++i)
    scans.push_back(scan_scene(s, look_at({0.1 * (i % 4) - 0.15, 0.1 * (i / 4) - 0.1, 2.5}, {0, 0, 0}, Vec3d(0, 1, 0)),
                               {64, 48, 50, 0, uint32_t(i + 1)}));
  const TexelModel m = make_model(std::move(scans));
  const CameraView v = make_view(look_at({0, 0, 2.4}, {0, 0, 0}, Vec3d(0, 1, 0)), 96, 72, 70);
  render::RenderOptions o;
  o.mode = Mode::Blend;
  o.compositor = Compositor::Lists;
  render::FrameStats st;
  const auto lists = render_opts(m, v, o, &st);
  EXPECT_GE(st.list_retries, 1);
  EXPECT_GE(st.list_max_fragments, 12u);
  EXPECT_GE(st.list_capacity, st.list_nodes);
  o.compositor = Compositor::Passes;
  const auto passes = render_opts(m, v, o);
  const auto mask = union_mask(passes.rgba, lists.rgba);
  EXPECT_GE(psnr_rgb(passes.rgba, lists.rgba, &mask), 40.0);
  // A budget below what the view needs is an error naming it, not a silently wrong image.
  o.compositor = Compositor::Lists;
  o.list_budget_mib = 1;
  try {
    render_opts(m, make_view(v.world_from_camera, 480, 360, 350), o);
    FAIL() << "expected a list budget error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("list budget"), std::string::npos) << e.what();
  }
  // A view whose first guess (4 fragments per sample) is over the budget but whose need is not
  // renders within it: one scan, one fragment per sample.
  std::vector<TexelImage> one;
  one.push_back(scan_scene(s, look_at({0, 0, 2.5}, {0, 0, 0}, Vec3d(0, 1, 0)), {64, 48, 50, 0, 1}));
  o.samples = 1;
  render::FrameStats st1;
  EXPECT_NO_THROW(render_opts(make_model(std::move(one)), make_view(v.world_from_camera, 128, 96, 93), o, &st1));
  EXPECT_GT(size_t(128 * 96 * 4) * render::kListNodeBytes, size_t(1) << 20);  // the first guess is over
  EXPECT_GT(st1.list_nodes, 1000u);
  EXPECT_LE(st1.list_capacity * render::kListNodeBytes, size_t(1) << 20);
}

// Best ties go to the lower scan index (DESIGN.md §4) in every compositor. Three scans, each of
// its own flat plane 1 cm nearer the view than the last (all within tau), scan 0 the smallest and
// farthest, scan 2 the largest and nearest; every exponent 0, so every competing w is exactly 1.
// Each pixel shows the lowest-index scan there: scan 0 in the centre, scan 1 around it, scan 2
// outside. Lists once gave ties to the nearest fragment (scan 2 everywhere).
TEST(Lists, BestTiesGoToTheLowerScanIndexAsProjectiveAndPasses) {
  const std::array<Eigen::Vector3i, 3> colors{Eigen::Vector3i(220, 30, 30), Eigen::Vector3i(30, 200, 30),
                                              Eigen::Vector3i(30, 30, 220)};
  const double half[3] = {0.3, 0.6, 0.9};
  std::vector<TexelImage> scans;
  for (int i = 0; i < 3; ++i) {
    Scene s;
    s.rects.push_back(Rect{2, 0.01 * i, {-half[i], -half[i]}, {half[i], half[i]}, colors[i], colors[i]});
    scans.push_back(scan_scene(s, look_at({0.04 * (i - 1), 0.03 * (1 - i), 2.5}, {0, 0, 0}, Vec3d(0, 1, 0)),
                               {96, 72, 60, 0, uint32_t(i + 1)}));
  }
  const TexelModel m = make_model(std::move(scans));
  const CameraView v = make_view(look_at({0, 0, 2.4}, {0, 0, 0}, Vec3d(0, 1, 0)), 96, 72, 70);
  render::RenderOptions o;
  o.mode = Mode::Best;
  o.samples = 1;
  o.reliability.alpha = o.reliability.beta = o.reliability.gamma = o.reliability.delta = 0;
  // The winning scan per pixel: -1 uncovered, 3 none of the scans' colours.
  auto winners = [&](const ImageU8& img) {
    std::vector<int> w(static_cast<size_t>(img.w) * img.h, -1);
    for (int y = 0; y < img.h; ++y)
      for (int x = 0; x < img.w; ++x) {
        if (img.at(x, y, 3) == 0) continue;
        int k = 3;
        for (int i = 0; i < 3; ++i)
          if (near_color(img, x, y, colors[static_cast<size_t>(i)], 4)) k = i;
        w[static_cast<size_t>(y) * img.w + x] = k;
      }
    return w;
  };
  std::map<Compositor, std::vector<int>> won;
  std::map<Compositor, ImageU8> images;
  for (Compositor c : {Compositor::Projective, Compositor::Passes, Compositor::Lists}) {
    o.compositor = c;
    const auto r = render_opts(m, v, o);
    const std::vector<int> w = winners(r.rgba);
    std::array<size_t, 5> count{};  // uncovered, scan 0, 1, 2, other
    for (int k : w) ++count[static_cast<size_t>(k + 1)];
    std::printf("%s: per scan %zu / %zu / %zu px, %zu other, %zu uncovered\n", render::to_string(c), count[1],
                count[2], count[3], count[4], count[0]);
    // Known pixels: the centre (x = 0), x = 0.45 m (scan 1's ring), x = 0.75 m (scan 2's).
    EXPECT_TRUE(near_color(r.rgba, 48, 36, colors[0], 4)) << render::to_string(c);
    EXPECT_TRUE(near_color(r.rgba, 61, 36, colors[1], 4)) << render::to_string(c);
    EXPECT_TRUE(near_color(r.rgba, 70, 36, colors[2], 4)) << render::to_string(c);
    // None of the scans' colours only along a rectangle's edge: there the surface reaches half a
    // cell beyond its outermost samples (model/boundary.h), whose colour the texture filter blends
    // with the black beyond the rectangle in its colour image.
    size_t inner_other = 0;
    for (int y = 1; y + 1 < v.intrinsics.h; ++y)
      for (int x = 1; x + 1 < v.intrinsics.w; ++x) {
        if (w[static_cast<size_t>(y) * v.intrinsics.w + x] != 3) continue;
        std::set<int> around;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if (const int k = w[static_cast<size_t>(y + dy) * v.intrinsics.w + x + dx]; k != 3) around.insert(k);
        inner_other += around.size() < 2;
      }
    EXPECT_EQ(inner_other, 0u) << render::to_string(c) << ": pixels of none of the colours away from an edge";
    EXPECT_GT(count[1], 100u) << render::to_string(c);
    EXPECT_GT(count[2], 100u) << render::to_string(c);
    won[c] = w;
    images[c] = r.rgba;
  }
  for (Compositor c : {Compositor::Passes, Compositor::Lists}) {
    size_t differ = 0;
    for (size_t i = 0; i < won[c].size(); ++i)
      differ += won[c][i] != won[Compositor::Projective][i] && won[c][i] != 3 && won[Compositor::Projective][i] != 3;
    // One pixel of this view has its centre on scan 0's edge (where its boundary vertices moved,
    // model/boundary.h): the rasterizer's fill rule leaves it out, the walk's edge tolerance
    // (projective.frag.glsl cross_points) takes it in, and the tie goes to scan 0 there.
    EXPECT_LE(differ, 1u) << render::to_string(c) << " vs projective: pixels whose winning scan differs";
    // The edges' colours agree too.
    const double db = psnr_rgb(images[c], images[Compositor::Projective]);
    std::printf("%s vs projective: %.1f dB\n", render::to_string(c), db);
    EXPECT_GE(db, 40.0) << render::to_string(c) << " vs projective";
  }
}

TEST(Xray, CompositesEveryFragmentFrontToBack) {
  const TexelModel m = two_layers();
  const CameraView v = make_view(look_at({0, 0, 3}, {0, 0, 0}, Vec3d(0, 1, 0)), 96, 72, 60);
  render::RenderOptions o;
  o.mode = Mode::Xray;
  o.xray_opacity = 0.5f;
  o.samples = 1;
  const auto x = render_opts(m, v, o);
  // Centre: red over blue. Straight colour = (a r + (1 - a) a b) / (1 - (1 - a)^2), alpha 0.75.
  const double a = 0.5;
  Eigen::Vector3i expect;
  const Eigen::Vector3i red(220, 30, 30), blue(30, 30, 220);
  for (int c = 0; c < 3; ++c) {
    const double lin = (a * srgb_to_lin(red[c] / 255.0) + (1 - a) * a * srgb_to_lin(blue[c] / 255.0)) / (1 - (1 - a) * (1 - a));
    expect[c] = static_cast<int>(std::lround(lin_to_srgb(lin) * 255));
  }
  EXPECT_TRUE(near_color(x.rgba, 48, 36, expect, 4))
      << int(x.rgba.at(48, 36, 0)) << "," << int(x.rgba.at(48, 36, 1)) << "," << int(x.rgba.at(48, 36, 2));
  EXPECT_NEAR(x.rgba.at(48, 36, 3), 191, 2);
  // Outside the red square (x = -1.3 m) only blue, at opacity a.
  EXPECT_TRUE(near_color(x.rgba, 22, 36, blue, 4));
  EXPECT_NEAR(x.rgba.at(22, 36, 3), 128, 2);
  // Blend shows only the front surface there.
  o.mode = Mode::Blend;
  const auto b = render_opts(m, v, o);
  EXPECT_TRUE(near_color(b.rgba, 48, 36, red, 4));
  // Depth complexity: two fragments in the centre, one outside, in different false colours.
  o.mode = Mode::Xray;
  o.xray_complexity = true;
  const auto cx = render_opts(m, v, o);
  EXPECT_EQ(cx.rgba.at(48, 36, 3), 255);
  EXPECT_FALSE(near_color(cx.rgba, 48, 36, Eigen::Vector3i(cx.rgba.at(22, 36, 0), cx.rgba.at(22, 36, 1), cx.rgba.at(22, 36, 2)), 10));

  // Xray composites back-facing fragments too, and its depth is the nearest composited fragment's
  // (any facing): 0 exactly where alpha is 0. A third scan sees two small planes at z = 1 from
  // behind (-z): one beside the blue plane (x = 1.1..1.5 m, nothing else on those pixels), one in
  // front of red and blue (y = 0.3..0.5 m). Their depth from the eye at z = 3 is 2 m (red: 2.5 m).
  // It also sees a wall at x = 1.8 m that faces the eye, or scan selection would drop the whole
  // scan as back-facing.
  Scene behind;
  behind.rects.push_back(Rect{2, 1.0, {1.1, -0.2}, {1.5, 0.2}, {30, 200, 30}, {30, 200, 30}});
  behind.rects.push_back(Rect{2, 1.0, {-0.2, 0.3}, {0.2, 0.5}, {30, 200, 30}, {30, 200, 30}});
  behind.rects.push_back(Rect{0, 1.8, {0.8, 0.3}, {1.2, 1.5}, {200, 200, 30}, {200, 200, 30}});
  std::vector<TexelImage> three = m.scans;
  three.push_back(scan_scene(behind, look_at({0.03, 0.02, -1.5}, {0, 0, 1}, Vec3d(0, 1, 0)), {192, 144, 80, 0, 3}));
  const TexelModel m3 = make_model(std::move(three));
  o.xray_complexity = false;
  for (int samples : {1, 4}) {
    o.samples = samples;
    const auto x3 = render_opts(m3, v, o);
    size_t covered = 0, mismatched = 0;
    for (int y = 0; y < x3.rgba.h; ++y)
      for (int px = 0; px < x3.rgba.w; ++px) {
        covered += x3.rgba.at(px, y, 3) > 0;
        mismatched += (x3.rgba.at(px, y, 3) > 0) != (x3.depth.at(px, y) > 0);
      }
    EXPECT_GT(covered, size_t(96 * 72 / 2)) << samples;
    EXPECT_EQ(mismatched, 0u) << samples << " samples: pixels where depth 0 and alpha 0 disagree";
    // Beside blue: only the back-facing plane, at opacity a and 2 m.
    EXPECT_TRUE(near_color(x3.rgba, 87, 36, Eigen::Vector3i(30, 200, 30), 4)) << samples;
    EXPECT_NEAR(x3.rgba.at(87, 36, 3), 128, 2) << samples;
    EXPECT_NEAR(x3.depth.at(87, 36), 2.0, 0.01) << samples;
    // In front of red: the back-facing plane is the nearest fragment composited.
    EXPECT_NEAR(x3.depth.at(48, 24), 2.0, 0.01) << samples;
    EXPECT_NEAR(x3.depth.at(48, 36), 2.5, 0.01) << samples;  // red, unchanged
    EXPECT_NEAR(x3.depth.at(22, 36), 3.0, 0.01) << samples;  // blue
  }
}

TEST(Lod, KeepsWhatIsVisibleOnSampleDatasets) {
  for (const char* name : {"7scenes-redkitchen-20", "open3d-icl-livingroom-5", "stanford-bunny-range"}) {
    const TexelModel m = first_scans(load_dataset(data_dir() / name), 5);
    // The middle scan's view at a quarter of its size: cells of about half a pixel.
    const CameraView v = render::resize_view(m.scan_view(m.scans.size() / 2), 160, 120);
    render::RenderOptions o;
    o.mode = Mode::Blend;
    o.lod = false;
    render::FrameStats full_st, lod_st;
    const auto full = render_opts(m, v, o, &full_st);
    o.lod = true;
    const auto lod = render_opts(m, v, o, &lod_st);
    const double db = psnr_composited(full.rgba, lod.rgba);
    int max_level = 0;
    for (int l : lod_st.levels) max_level = std::max(max_level, l);
    std::printf("%s: LOD vs full %.2f dB; %zu vs %zu triangles (max level %d)\n", name, db, lod_st.triangles,
                full_st.triangles, max_level);
    EXPECT_GE(db, 38.0) << name;
    EXPECT_GE(max_level, 1) << name;
    EXPECT_LT(lod_st.triangles * 2, full_st.triangles) << name;
  }
}

TEST(MaxScans, DrawsOnlyTheChosenScans) {
  const TexelModel m = two_layers();
  const CameraView v = make_view(look_at({0, 0, 3}, {0, 0, 0}, Vec3d(0, 1, 0)), 96, 72, 60);
  render::RenderOptions o;
  o.mode = Mode::Blend;
  o.max_scans = 1;
  render::FrameStats st;
  render_opts(m, v, o, &st);
  EXPECT_EQ(st.scans_drawn, 1);
  EXPECT_EQ(st.scans_culled, 1);
  o.max_scans = 0;
  render_opts(m, v, o, &st);
  EXPECT_EQ(st.scans_drawn, 2);
}

TEST(Lod, CoarseLevelsLeaveNoCracks) {
  // One real scan from beside its own camera, at coarse levels: every pixel the full-resolution
  // surface covers with its whole neighbourhood stays covered (cracks between levels would open
  // pixel-wide seams there).
  for (const char* name : {"open3d-icl-livingroom-5", "7scenes-redkitchen-20"}) {
    const TexelModel m = first_scans(load_dataset(data_dir() / name), 1);
    CameraView v = render::resize_view(m.scan_view(0), 320, 240);
    v.world_from_camera = v.world_from_camera * synth::look_at({0.05, 0.03, 0}, {0, 0, -2}, Vec3d(0, 1, 0));
    render::RenderOptions o;
    o.mode = Mode::Default;
    o.samples = 1;
    o.lod = false;
    const auto full = render_opts(m, v, o);
    o.lod = true;
    o.lod_pixels = 8;  // forces levels 2-3 here
    render::FrameStats st;
    const auto lod = render_opts(m, v, o, &st);
    ASSERT_GE(st.levels[0], 2) << name;
    size_t interior = 0, cracks = 0;
    for (int y = 1; y + 1 < v.intrinsics.h; ++y)
      for (int x = 1; x + 1 < v.intrinsics.w; ++x) {
        bool all = true;
        for (int dy = -1; dy <= 1 && all; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if (full.rgba.at(x + dx, y + dy, 3) == 0) all = false;
        if (!all) continue;
        ++interior;
        cracks += lod.rgba.at(x, y, 3) == 0;
      }
    std::printf("%s: level %d, %zu of %zu interior pixels uncovered\n", name, st.levels[0], cracks, interior);
    EXPECT_GT(interior, 20000u);
    EXPECT_LE(cracks, 2u) << name;  // without the seam fans: 22 (ICL) and 15 (7-Scenes)
  }
}

// Scans of one size beyond what one texture array holds (llvmpipe: 2 GiB per texture) go into
// several groups; TEXEL_GROUP_LAYERS forces that split here (read when the scans are uploaded, as
// the refused 0 at the end shows): every mode and compositor gives the image of one group.
TEST(Groups, ManyGroupsOfOneSizeRenderAsOne) {
  const TexelModel m = first_scans(load_dataset(data_dir() / "7scenes-redkitchen-20"), 5);
  const CameraView v = render::resize_view(m.scan_view(2), 160, 120);
  render::Renderer one(gl(), m);
  ::setenv("TEXEL_GROUP_LAYERS", "2", 1);
  render::Renderer three(gl(), m);  // groups of 2, 2 and 1 scans
  ::unsetenv("TEXEL_GROUP_LAYERS");
  struct Case {
    Mode mode;
    Compositor compositor;
  };
  for (const Case c : {Case{Mode::Default, Compositor::Auto}, Case{Mode::ScanId, Compositor::Auto},
                       Case{Mode::Best, Compositor::Passes}, Case{Mode::Best, Compositor::Projective},
                       Case{Mode::Blend, Compositor::Passes}, Case{Mode::Blend, Compositor::Projective},
                       Case{Mode::Blend, Compositor::Lists}}) {
    render::RenderOptions o;
    o.mode = c.mode;
    o.compositor = c.compositor;
    const auto a = one.render(v, o), b = three.render(v, o);
    const int diff = max_abs_diff(a.rgba, b.rgba);
    const auto mask = union_mask(a.rgba, b.rgba);
    const double db = psnr_rgb(a.rgba, b.rgba, &mask);
    std::printf("%s / %s: one group vs three, max difference %d, %.1f dB\n", render::to_string(c.mode),
                render::to_string(c.compositor), diff, db);
    // Projective blend with supersampling decides per group which pixels it may search once (a
    // group's scan whose coverage begins inside the pixel sends that group's pixel to its
    // supersamples), an approximation that agrees with passes at 40 dB (compositor tests); every
    // other path is the same image.
    // Passes with one group takes the front from the layers, with three from a front pass: the
    // same surface, its point rounded differently; the colour held along a moved boundary sample's
    // reach (scan_textures.glsl color_point) changes across a cell border that runs along the move,
    // so a pixel centre on one may take either colour.
    if (c.mode == Mode::Blend && c.compositor == Compositor::Projective)
      EXPECT_GE(db, 40.0);
    else if (c.compositor == Compositor::Passes)
      EXPECT_GE(db, 60.0) << render::to_string(c.mode) << " passes";
    else
      EXPECT_LE(diff, 1) << render::to_string(c.mode) << " " << render::to_string(c.compositor);
  }
  ::setenv("TEXEL_GROUP_LAYERS", "0", 1);
  EXPECT_NE(error_of([&] { render::Renderer r(gl(), m); }).find("TEXEL_GROUP_LAYERS"), std::string::npos);
  ::unsetenv("TEXEL_GROUP_LAYERS");
}

// `texel info --gpu`'s frame figures are what the renderer holds for that frame: the layers per
// drawn scan, and whether every scan the view draws fits the layer budget (one geometry pass) or
// not. Scan 4 is moved 100 m behind the others, out of the view: the renderer culls it, and the
// report counts only the 4 scans drawn.
TEST(GpuReport, FrameFiguresAreWhatTheRendererHolds) {
  TexelModel m = first_scans(load_dataset(data_dir() / "7scenes-redkitchen-20"), 5);
  m.scans[4].world_from_color.block<3, 1>(0, 3) += 100.0 * m.scans[1].world_from_color.block<3, 1>(0, 2);
  render::GpuFrame f;
  f.view = "scan:1";
  f.width = 160;
  f.height = 120;
  const CameraView v = render::resize_view(render::select_view(m, f.view), f.width, f.height);
  render::Renderer r(gl(), m);
  // 4 MiB: the 4 drawn scans' layers at 160x120 and 4 samples (0.9 MiB each), not 5; 1 MiB: one.
  for (const double budget : {1024.0, 4.0, 1.0}) {
    f.layer_budget_mib = budget;
    const auto j = render::describe_gpu(m, f);
    const auto& fr = j["frame"];
    EXPECT_EQ(fr["width"].get<int>(), 160);
    EXPECT_EQ(fr["height"].get<int>(), 120);
    EXPECT_EQ(fr["layer_bytes_per_scan"].get<size_t>(), size_t{160 * 2} * 120 * 2 * 12);
    render::RenderOptions o;
    o.mode = Mode::Best;
    o.compositor = Compositor::Passes;
    o.layer_budget_mib = budget;
    r.render(v, o);
    const render::FrameStats& st = r.last_frame();
    ASSERT_EQ(st.scans_drawn, 4);
    EXPECT_EQ(st.scans_culled, 1);
    EXPECT_EQ(fr["scans_drawn"].get<int>(), st.scans_drawn);
    std::printf("budget %.0f MiB: the report fits %d layers, the renderer %s\n", budget, fr["layers_fit"].get<int>(),
                st.layers_fit ? "drew every scan into its layer" : "drew batches");
    EXPECT_EQ(fr["one_geometry_pass"].get<bool>(), st.layers_fit);
    EXPECT_EQ(st.layers_fit, budget > 1);
    // The layers held: every drawn scan's when they fit, one batch's otherwise.
    const size_t held = st.layers_fit ? 4 : size_t(fr["layers_fit"].get<int>());
    EXPECT_EQ(st.layer_bytes, held * fr["layer_bytes_per_scan"].get<size_t>());
  }
}

// One function decides how many layers fit and whether even one does (the renderer's
// layers_that_fit and info --gpu): the budget, three quarters of the free memory (layers held
// counting as free), and the 2 GiB texture cap, in that order.
TEST(GpuReport, LayerFitIsOneDecision) {
  using render::FrameTargets;
  gpu::Limits l;
  l.max_array_layers = 2048;
  const int64_t per = FrameTargets::bytes_per_layer(160, 120, 2);  // 0.9 MiB
  FrameTargets::LayerFit f = FrameTargets::fit_layers(160, 120, 2, 4.0, 0, l);
  EXPECT_EQ(f.layers, 4);
  EXPECT_TRUE(f.one_fits);
  EXPECT_EQ(f.limited_by, nullptr);
  f = FrameTargets::fit_layers(160, 120, 2, 0.5, 0, l);
  EXPECT_EQ(f.layers, 1);  // the renderer still gets one
  EXPECT_FALSE(f.one_fits);
  EXPECT_STREQ(f.limited_by, "layer_budget");
  l.free_bytes = per;  // three quarters of one layer free
  f = FrameTargets::fit_layers(160, 120, 2, 1024.0, 0, l);
  EXPECT_EQ(f.layers, 1);
  EXPECT_STREQ(f.limited_by, "free_memory");
  f = FrameTargets::fit_layers(160, 120, 2, 1024.0, 1, l);  // one layer held: it counts as free
  EXPECT_EQ(f.layers, 1);
  EXPECT_TRUE(f.one_fits);
  l.free_bytes.reset();
  // 16384 x 16384 supersamples: an RG32UI layer of 2 GiB, over llvmpipe's cap whatever the budget.
  f = FrameTargets::fit_layers(8192, 8192, 2, 1e9, 0, l);
  EXPECT_EQ(f.layers, 1);
  EXPECT_FALSE(f.one_fits);
  EXPECT_STREQ(f.limited_by, "texture_size");
  gl().make_current();
  EXPECT_EQ(FrameTargets::layers_that_fit(160, 120, 2, 4.0),
            FrameTargets::fit_layers(160, 120, 2, 4.0, 0, gpu::query_limits()).layers);
}

// info --gpu counts the layers from the memory free less the frame's targets: the renderer asks
// once it has allocated them (a driver that reports 64 MiB free: TEXEL_GPU_MEMORY_MIB).
TEST(GpuReport, LayersAreCountedFromTheMemoryLeftByTheTargets) {
  const TexelModel m = first_scans(load_dataset(data_dir() / "7scenes-redkitchen-20"), 2);
  render::GpuFrame f;
  f.view = "scan:1";
  f.width = 160;
  f.height = 120;
  f.layer_budget_mib = 1024;
  ::setenv("TEXEL_GPU_MEMORY_MIB", "64", 1);
  const auto j = render::describe_gpu(m, f);
  ::unsetenv("TEXEL_GPU_MEMORY_MIB");
  const auto& fr = j["frame"];
  const int64_t free = int64_t{64} << 20, targets = render::FrameTargets::target_bytes(160, 120, 2);
  EXPECT_EQ(fr["free_bytes"].get<int64_t>(), free);
  EXPECT_EQ(fr["free_bytes_after_targets"].get<int64_t>(), free - targets);
  gpu::Limits l;
  l.max_array_layers = j["limits"]["max_array_layers"].get<int>();
  l.free_bytes = free - targets;
  const int expected = render::FrameTargets::fit_layers(160, 120, 2, 1024, 0, l).layers;
  l.free_bytes = free;
  EXPECT_LT(expected, render::FrameTargets::fit_layers(160, 120, 2, 1024, 0, l).layers);  // 50, not 54
  EXPECT_EQ(fr["layers_fit"].get<int>(), expected);
  EXPECT_TRUE(fr["one_layer_fits"].get<bool>());
}

// Frustum culling per tile draws only the tiles in view, and what it drops is never seen: a
// zoomed view (3x the focal length) draws under half of the scans' triangles, and its image is
// the middle of a view three times as large with the same focal length (the same pixel rays),
// which has every tile in view.
TEST(Tiles, CullingDropsOnlyWhatIsOutOfView) {
  const TexelModel m = first_scans(load_dataset(data_dir() / "open3d-icl-livingroom-5"), 3);
  CameraView zoom = render::resize_view(m.scan_view(1), 160, 120);
  zoom.intrinsics.fx *= 3;
  zoom.intrinsics.fy *= 3;
  CameraView wide = zoom;
  wide.intrinsics.w = 3 * zoom.intrinsics.w;
  wide.intrinsics.h = 3 * zoom.intrinsics.h;
  wide.intrinsics.cx += zoom.intrinsics.w;
  wide.intrinsics.cy += zoom.intrinsics.h;
  for (const Mode mode : {Mode::Default, Mode::Blend}) {
    render::RenderOptions o;
    o.mode = mode;
    o.compositor = Compositor::Passes;
    o.lod = false;  // the level depends on what is in view
    render::FrameStats zs, ws;
    const auto z = render_opts(m, zoom, o, &zs);
    const auto w = render_opts(m, wide, o, &ws);
    ImageU8 middle(zoom.intrinsics.w, zoom.intrinsics.h, 4);
    for (int y = 0; y < middle.h; ++y)
      for (int x = 0; x < middle.w; ++x)
        for (int c = 0; c < 4; ++c) middle.at(x, y, c) = w.rgba.at(x + middle.w, y + middle.h, c);
    const double db = psnr_composited(z.rgba, middle);
    std::printf("%s: zoomed view %zu triangles, wide view %zu; %.1f dB against the wide view's middle\n",
                mode == Mode::Default ? "default" : "blend", zs.triangles, ws.triangles, db);
    EXPECT_LT(zs.triangles * 2, ws.triangles);
    EXPECT_GE(db, 45.0);
  }
}

// Every level's triangles are uploaded in two parts per tile (gpu_scans.h TileSlice): those with
// a_t = 1, drawn without gl_PrimitiveID, then the rest, whose a_t the buffer holds at the tile's
// base. Checked against build_lod on KITTI's one lidar scan (13 % of its triangles have a_t < 1;
// a single scan, so no free-space evidence): each triangle in one part of one tile, with its a_t.
TEST(Tiles, TrianglesAreSplitByTheirTriangleReliability) {
  const TexelModel m = load_dataset(data_dir() / "kitti-object-000000");
  ASSERT_EQ(m.scans.size(), 1u);
  gl().make_current();
  const render::GpuScans scans(m);
  const render::ScanGroup& g = scans.groups().at(0);
  auto read = [](GLuint buffer, auto& out) {
    GLint64 bytes = 0;
    glGetNamedBufferParameteri64v(buffer, GL_BUFFER_SIZE, &bytes);
    out.resize(static_cast<size_t>(bytes) / sizeof(out[0]));
    glGetNamedBufferSubData(buffer, 0, bytes, out.data());
  };
  std::vector<uint32_t> elements;
  std::vector<float> a_t;
  std::vector<int32_t> rows;
  read(g.elements.id(), elements);
  read(scans.triangle_a_t_buffer(), a_t);
  read(scans.tile_attribs(), rows);
  const std::vector<LodLevel> lod = build_lod(m.scans[0], g.levels);
  // A triangle with a moved corner (model/boundary.h) is stored with its a_t negated, among the rest.
  const std::vector<uint8_t> moves = boundary_moves(lod[0], m.scans[0].grid.w, m.scans[0].grid.h);
  size_t rest_total = 0;
  for (int L = 0; L < g.levels; ++L) {
    std::map<std::array<uint32_t, 3>, float> expected;  // a triangle's sorted corners -> a_t
    const LodLevel& lv = lod[static_cast<size_t>(L)];
    for (size_t t = 0; t < lv.a_t.size(); ++t) {
      std::array<uint32_t, 3> k{lv.indices[3 * t], lv.indices[3 * t + 1], lv.indices[3 * t + 2]};
      std::sort(k.begin(), k.end());
      expected[k] = lv.a_t[t];
    }
    const render::ScanTriangles& tri = g.triangles[0][static_cast<size_t>(L)];
    size_t seen = 0, rest = 0, wrong = 0;
    for (const render::TileSlice& ts : tri.tiles) {
      if (ts.indices() == 0) continue;
      const int32_t* row = &rows.at(4 * size_t{ts.instance});
      EXPECT_EQ(row[0], 0);
      EXPECT_EQ(row[2], L);
      for (int part = 0; part < 2; ++part)
        for (GLuint i = 0; i < ts.index_count[part]; i += 3) {
          std::array<uint32_t, 3> k;
          std::copy_n(&elements.at(ts.first_index[part] + i), 3, k.begin());
          std::sort(k.begin(), k.end());
          const auto it = expected.find(k);
          ASSERT_NE(it, expected.end()) << "level " << L << ": a triangle build_lod does not draw";
          const float got = part == 0 ? 1.0f : a_t.at(static_cast<size_t>(row[1]) + i / 3);
          const bool moved = triangle_moves(moves, k.data());
          wrong += std::abs(got) != it->second || (got < 0.0f) != moved || (part == 1) != (it->second < 1.0f || moved);
          expected.erase(it);
          ++seen;
          rest += part;
        }
    }
    std::printf("level %d: %zu triangles, %zu with a_t < 1\n", L, seen, rest);
    EXPECT_EQ(wrong, 0u) << "level " << L;
    EXPECT_TRUE(expected.empty()) << "level " << L << ": " << expected.size() << " triangles in no tile";
    EXPECT_EQ(tri.a_t_count, rest);
    EXPECT_EQ(tri.index_count, 3 * seen);
    if (L == 0) {
      EXPECT_GT(rest * 20, seen);  // the test has rests to check: over 5 % at full resolution
    }
    rest_total += rest;
  }
  EXPECT_LE(rest_total, a_t.size());  // only the rest have a_t entries
}
