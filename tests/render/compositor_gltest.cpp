// The projective and passes compositors give the same best / blend image (PSNR >= 40 dB), on
// constructed scenes and on every sample dataset the importers can read.
#include <filesystem>

#include "render/render_support.h"
#include "texel/core/error.h"
#include "texel/io/dataset.h"
#include "texel/render/compositor.h"
#include "texel/render/gpu_scans.h"
#include "texel/render/view_select.h"
#include "texel/synth/synthesize.h"

using namespace texel;
using namespace texel::test;
using render::Compositor;
using render::Mode;

namespace {

// PSNR of RGB where either image is covered, and coverage disagreement.
void expect_agree(const TexelModel& m, const CameraView& v, const std::string& what, int samples = 1) {
  for (Mode mode : {Mode::Best, Mode::Blend}) {
    const auto p = render_with(m, v, mode, Compositor::Projective, samples);
    const auto q = render_with(m, v, mode, Compositor::Passes, samples);
    std::vector<uint8_t> mask(static_cast<size_t>(v.intrinsics.w) * v.intrinsics.h);
    size_t covered = 0, alpha_diff = 0;
    for (int y = 0; y < v.intrinsics.h; ++y)
      for (int x = 0; x < v.intrinsics.w; ++x) {
        const bool c = p.rgba.at(x, y, 3) > 0 || q.rgba.at(x, y, 3) > 0;
        mask[static_cast<size_t>(y) * v.intrinsics.w + x] = c;
        covered += c;
        alpha_diff += p.rgba.at(x, y, 3) != q.rgba.at(x, y, 3);
      }
    const double db = psnr_rgb(p.rgba, q.rgba, &mask);
    std::printf("%s %s: projective vs passes PSNR %.2f dB over %zu px (%zu alpha differ); %.0f vs %.0f ms\n",
                what.c_str(), render::to_string(mode), db, covered, alpha_diff, p.gpu_ms, q.gpu_ms);
    EXPECT_GE(db, 40.0) << what << " " << render::to_string(mode);
    EXPECT_GT(covered, mask.size() / 20) << what;
  }
}

TexelModel first_scans(const TexelModel& m, size_t n) {
  TexelModel out = m;
  if (out.scans.size() > n) out.scans.resize(n);
  out.finalize();
  return out;
}

}  // namespace

TEST(Compositors, AgreeOnACheckeredStepScene) {
  Scene s;
  const Eigen::Vector3i a(230, 200, 60), b(30, 90, 160);
  s.rects.push_back(Rect{2, 0.5, {-1.5, -1.0}, {0.0, 1.0}, a, b, 0.15});
  s.rects.push_back(Rect{2, 0.0, {0.0, -1.0}, {1.5, 1.0}, b, a, 0.1});
  s.rects.push_back(Rect{0, 0.0, {-1.0, 0.0}, {1.0, 0.5}, a, Eigen::Vector3i(200, 60, 60), 0.12});
  std::vector<TexelImage> scans;
  const Vec3d eyes[4] = {{0.3, 0, 3}, {2.5, 0.4, 1.2}, {-1, -1.5, 2.5}, {1.5, 1.5, 2}};
  for (int i = 0; i < 4; ++i)
    scans.push_back(scan_scene(s, look_at(eyes[i], {0, 0, 0.2}, Vec3d(0, 0, 1)), {96, 72, 80, 0.003, uint32_t(i + 1)}));
  const TexelModel m = make_model(std::move(scans));
  expect_agree(m, make_view(look_at({2.2, -1.0, 2.2}, {0, 0, 0.2}, Vec3d(0, 0, 1)), 128, 96, 110), "step scene", 4);
}

TEST(Compositors, AgreeOnSampleDatasets) {
  int tried = 0;
  for (const char* name : {"7scenes-redkitchen-20", "open3d-icl-livingroom-5", "stanford-bunny-range",
                           "kitti-object-000000"}) {
    const auto dir = data_dir() / name;
    TexelModel m;
    try {
      m = load_dataset(dir);
    } catch (const Error& e) {
      std::printf("%s: not readable in this build (%s)\n", name, e.what());
      continue;
    }
    ++tried;
    m = first_scans(m, 5);
    CameraView v = render::resize_view(m.scan_view(m.scans.size() / 2), 160, 120);
    expect_agree(m, v, name);
    expect_agree(m, v, std::string(name) + " (4 samples)", 4);
  }
  if (tried == 0) GTEST_SKIP() << "no importer for the sample datasets yet";
}

// Range noise makes every surface fold, and the supersamples of one pixel meet different triangles
// at different depths. The pixel-rate blend that session 13 removed (one search per pixel, the
// colour fetched at each sample's front point moved by the crossing's offset) agreed with passes at
// 38.8 dB here; searching every sample agrees at 65 dB.
TEST(Compositors, AgreeOnANoisySynthRoomAtFourSamples) {
  synth::SynthOptions o;
  o.seed = 4;
  o.ladar.sigma0 = 0.005;
  o.ladar.sigma1 = 0.006;
  const auto dir = temp_dir() / "room";
  synth::synthesize(o, dir);
  const TexelModel m = load_dataset(dir);
  ASSERT_FALSE(m.test_views.empty());
  expect_agree(m, m.test_views[0], "noisy synth room (4 samples)", 4);
}

// The scans' parameters go in a uniform block when they fit one (64 KiB on llvmpipe: 204 scans)
// and in a storage block otherwise; both give the same image. Here the same four scans, once
// alone and once followed by 206 small ones that are left out.
TEST(Compositors, UniformAndStorageBlockScanParametersRenderTheSame) {
  Scene s;
  const Eigen::Vector3i a(230, 200, 60), b(30, 90, 160);
  s.rects.push_back(Rect{2, 0.5, {-1.5, -1.0}, {0.0, 1.0}, a, b, 0.15});
  s.rects.push_back(Rect{2, 0.0, {0.0, -1.0}, {1.5, 1.0}, b, a, 0.1});
  std::vector<TexelImage> scans;
  const Vec3d eyes[4] = {{0.3, 0, 3}, {2.5, 0.4, 1.2}, {-1, -1.5, 2.5}, {1.5, 1.5, 2}};
  for (int i = 0; i < 4; ++i)
    scans.push_back(scan_scene(s, look_at(eyes[i], {0, 0, 0.2}, Vec3d(0, 0, 1)), {96, 72, 80, 0.003, uint32_t(i + 1)}));
  std::vector<TexelImage> many = scans;
  std::vector<int> extra;
  for (int i = 0; i < 206; ++i) {
    many.push_back(scan_scene(s, look_at({0.1 * i, 0, 3}, {0, 0, 0}, Vec3d(0, 0, 1)), {8, 6, 8, 0, uint32_t(i + 9)}));
    extra.push_back(4 + i);
  }
  const TexelModel m = make_model(std::move(scans)), big = make_model(std::move(many));
  ASSERT_GT(big.scans.size() * sizeof(render::ScanGpu), size_t{65536});  // past any uniform block
  const CameraView v = make_view(look_at({2.2, -1.0, 2.2}, {0, 0, 0.2}, Vec3d(0, 0, 1)), 128, 96, 110);
  for (Mode mode : {Mode::Default, Mode::Best, Mode::Blend})
    for (Compositor c : {Compositor::Projective, Compositor::Passes}) {
      if (mode == Mode::Default && c == Compositor::Passes) continue;
      const auto small_r = render_with(m, v, mode, c, 4);
      const auto big_r = render_with(big, v, mode, c, 4, extra);
      const double db = psnr_rgb(small_r.rgba, big_r.rgba);
      std::printf("%s / %s: 4 scans (uniform block) vs 210 with 206 left out (storage block): %.2f dB, max %d\n",
                  render::to_string(mode), render::to_string(c), db, max_abs_diff(small_r.rgba, big_r.rgba));
      // The small scans change sigma_ref (DESIGN.md §4, a_r), so blend may round one level apart.
      EXPECT_LE(max_abs_diff(small_r.rgba, big_r.rgba), 1) << render::to_string(mode);
      EXPECT_GE(db, 80.0) << render::to_string(mode);
    }
}

// auto (the default) runs passes when every drawn scan fits a layer (one geometry pass); beyond,
// projective where its searches (covered supersamples x drawn scans) cost less than passes' second
// geometry pass, the faster one in the measured configurations. It gives exactly the image of
// the compositor it picked. The frame's covered
// supersamples are counted exactly.
TEST(Compositors, AutoRunsTheCheaperCompositorAndGivesItsImage) {
  using render::choose_compositor;
  // Measured with texel bench beyond the layer budget (docs/PERFORMANCE.md "The cost model after
  // the silhouettes"; ms, projective vs passes in batches; triangles, covered supersamples, scans,
  // walk cells): the 10-scan synth room at 640x360, 6.0 M triangles, 93 % of the pixels covered ...
  EXPECT_EQ(choose_compositor(5'962'909, 215'261, 10, 50.4), Compositor::Passes);  // best 3349 vs 1504, blend 3146 vs 1356
  // ... ICL's 5 frames at scan:0, where the window spans about one cell: projective was the faster
  // here until the silhouettes (session 22) made its walk search the cells that moved vertices reach ...
  EXPECT_EQ(choose_compositor(2'614'799, 274'000, 5, 6.5), Compositor::Passes);  // best 732 vs 649, blend 800 vs 704
  EXPECT_EQ(choose_compositor(2'614'799, 1'095'000, 5, 6.5), Compositor::Passes);  // 4 samples: 1990 vs 1032
  // ... 7-Scenes' 20 frames (LOD: 6.6 M triangles) ...
  EXPECT_EQ(choose_compositor(6'640'000, 294'000, 20, 101.1), Compositor::Passes);  // 9652 vs 1541
  // ... a synth with 1 % range noise (sigma1 0.01): long windows, 38.6 cells over 6 scans ...
  EXPECT_EQ(choose_compositor(219'662, 307'000, 6, 38.6), Compositor::Passes);  // 2259 vs 245
  // ... KITTI's lidar strip, one spherical scan of 34 k triangles covering 51 % of 1224x370 ...
  EXPECT_EQ(choose_compositor(33'556, 232'000, 1, 4.1), Compositor::Passes);  // 260 vs 96
  // ... a frame with few covered supersamples and many triangles, where the walk is cheaper than a
  // second geometry pass (the model's other side) ...
  EXPECT_EQ(choose_compositor(5'962'909, 2'000, 10, 50.4), Compositor::Projective);  // 34 vs 894 ms extra
  // ... and the Stanford bunny's 18 k triangles in a 2x2 view, where the full-screen passes' fixed cost decides.
  EXPECT_EQ(choose_compositor(18'398, 2, 3, 3.0), Compositor::Passes);  // 10 vs 3 ms extra
  EXPECT_EQ(choose_compositor(0, 0, 0, 0.0), Compositor::Passes);

  Scene s;
  s.rects.push_back(Rect{2, 0.0, {-1.5, -1.0}, {1.5, 1.0}, {230, 200, 60}, {30, 90, 160}, 0.15});
  std::vector<TexelImage> scans;
  for (int i = 0; i < 3; ++i)
    scans.push_back(scan_scene(s, look_at({0.6 * i - 0.6, 0.2, 3}, {0, 0, 0}, Vec3d(0, 1, 0)), {192, 144, 160, 0.003, uint32_t(i + 1)}));
  const TexelModel m = make_model(std::move(scans));
  gpu::Context& ctx = gl();
  render::Renderer r(ctx, m);
  const CameraView v = make_view(look_at({0.3, 0.1, 2.5}, {0, 0, 0}, Vec3d(0, 1, 0)), 128, 96, 120);
  const size_t px = size_t(v.intrinsics.w) * size_t(v.intrinsics.h);
  for (Mode mode : {Mode::Best, Mode::Blend})
    for (int samples : {1, 16}) {
      render::RenderOptions o;
      o.mode = mode;
      o.samples = samples;
      ASSERT_EQ(o.compositor, Compositor::Auto);
      const auto a = r.render(v, o);
      const render::FrameStats& st = r.last_frame();
      const Compositor picked = st.compositor;
      ASSERT_TRUE(picked == Compositor::Projective || picked == Compositor::Passes);
      if (samples == 1) {  // covered supersamples = the pixels with alpha
        size_t opaque = 0;
        for (size_t i = 3; i < a.rgba.data.size(); i += 4) opaque += a.rgba.data[i] > 0;
        EXPECT_EQ(st.covered_samples, opaque);
        EXPECT_GT(opaque, px / 2);
      } else {
        EXPECT_GT(st.covered_samples, px * 16 / 2);
        EXPECT_LE(st.covered_samples, px * 16);
      }
      // Every scan fits a passes layer here, so auto runs passes in one geometry pass, which was
      // the faster in every frame measured (docs/PERFORMANCE.md "One geometry pass"); the cost
      // model decides only for frames beyond the layers.
      EXPECT_TRUE(st.layers_fit);
      const Compositor expected = Compositor::Passes;
      EXPECT_EQ(picked, expected) << render::to_string(mode) << ", " << samples << " samples, " << st.triangles
                                  << " triangles, " << st.covered_samples << " covered";
      o.compositor = picked;
      const auto b = r.render(v, o);
      std::printf("%s, %d samples: auto ran %s\n", render::to_string(mode), samples, render::to_string(picked));
      EXPECT_EQ(max_abs_diff(a.rgba, b.rgba), 0);
    }
}

// passes in one geometry pass (every scan in its layer, the front made from the layers) and in
// batches (a layer budget too small for two scans: the front pass, then each scan drawn again into
// the one layer and ranked) give the same image, and auto leaves the one pass to the cost model.
TEST(Compositors, PassesInBatchesGivesTheOnePassImage) {
  Scene s;
  s.rects.push_back(Rect{2, 0.0, {-1.5, -1.0}, {1.5, 1.0}, {230, 200, 60}, {30, 90, 160}, 0.15});
  s.rects.push_back(Rect{2, 0.4, {-0.5, -0.4}, {0.3, 0.5}, {200, 40, 40}, {240, 240, 240}, 0.1});
  std::vector<TexelImage> scans;
  for (int i = 0; i < 3; ++i)
    scans.push_back(scan_scene(s, look_at({0.6 * i - 0.6, 0.2, 3}, {0, 0, 0}, Vec3d(0, 1, 0)), {192, 144, 160, 0.003, uint32_t(i + 1)}));
  const TexelModel m = make_model(std::move(scans));
  render::Renderer r(gl(), m);
  const CameraView v = make_view(look_at({0.3, 0.1, 2.5}, {0, 0, 0}, Vec3d(0, 1, 0)), 128, 96, 120);
  for (Mode mode : {Mode::Best, Mode::Blend}) {
    render::RenderOptions o;
    o.mode = mode;
    o.compositor = Compositor::Passes;
    const auto one = r.render(v, o);
    EXPECT_TRUE(r.last_frame().layers_fit);
    o.layer_budget_mib = 1;  // 128x96 at 4 samples: 0.56 MiB per layer
    const auto batched = r.render(v, o);
    EXPECT_FALSE(r.last_frame().layers_fit);
    EXPECT_EQ(r.last_frame().compositor, Compositor::Passes);
    const double db = psnr_rgb(one.rgba, batched.rgba);
    std::printf("%s: passes in one pass vs in batches of one layer: %.2f dB, max %d\n", render::to_string(mode), db,
                max_abs_diff(one.rgba, batched.rgba));
    EXPECT_GE(db, 60.0) << render::to_string(mode);
    size_t alpha_diff = 0;  // the same front: the same coverage
    for (size_t i = 3; i < one.rgba.data.size(); i += 4) alpha_diff += one.rgba.data[i] != batched.rgba.data[i];
    EXPECT_EQ(alpha_diff, 0u) << render::to_string(mode);
    // A GPU with little memory free: batches (the budget is three quarters of what is free, the
    // layers held counting as free), not an out-of-memory error.
    o.layer_budget_mib = 1024;
    r.render(v, o);  // three layers held
    setenv("TEXEL_GPU_MEMORY_MIB", "0.5", 1);
    const auto small = r.render(v, o);
    unsetenv("TEXEL_GPU_MEMORY_MIB");
    EXPECT_FALSE(r.last_frame().layers_fit);
    EXPECT_GE(psnr_rgb(one.rgba, small.rgba), 60.0) << render::to_string(mode);
    o.compositor = Compositor::Auto;  // beyond the layers: the cost model's pick
    o.layer_budget_mib = 1;
    r.render(v, o);
    EXPECT_EQ(r.last_frame().compositor, render::choose_compositor(r.last_frame().triangles, r.last_frame().covered_samples,
                                                                   r.last_frame().scans_drawn, r.last_frame().walk_cells));
  }
}
