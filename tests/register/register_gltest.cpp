// `texel register` on `texel synth` datasets (GL): refined poses against true_poses.json, for
// z and range depth with the default ladar noise and beam; and on the real 7-Scenes sample, where
// refinement must not make the leave-one-out blend PSNR worse.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "register/analytic_scans.h"
#include "support/test_support.h"
#include "texel/eval/evaluate.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/register/register.h"
#include "texel/synth/synthesize.h"

using namespace texel;
using namespace texel::test;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

Mat4d matrix_of(const json& rows) {
  Mat4d m;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) m(i, j) = rows.at(i).at(j).get<double>();
  return m;
}

// max_m: the translation bound (the 2 mm at the default 160x120 grid).
void check_synth(DepthType type, int depth_w = 0, int depth_h = 0, int scans = 0, double max_m = 0.002, int stride = 0) {
  const fs::path dir = temp_dir();
  synth::SynthOptions o;
  o.seed = 3;
  o.depth_type = type;
  if (depth_w > 0) {
    o.depth_w = depth_w, o.depth_h = depth_h;
    o.color_w = depth_w / 2, o.color_h = depth_h / 2;  // colour plays no part in point-to-plane
  }
  if (scans > 0) o.scans = scans;
  o.pose_error_deg = 1;
  o.pose_error_m = 0.02;
  synth::synthesize(o, dir / "in");
  std::ifstream tf(dir / "in" / "true_poses.json");
  const json truth = json::parse(tf);
  reg::RegisterOptions ro;
  ro.stride = stride;
  const reg::RegisterReport r = reg::register_dataset(dir / "in", dir / "out", ro);
  std::fputs(reg::format_report(r).c_str(), stdout);
  ASSERT_TRUE(r.refined) << r.message;
  const TexelModel m = load_dataset(dir / "out");
  const json& f = truth.at("frames");
  ASSERT_EQ(m.scans.size(), f.size());
  const Mat4d t0 = matrix_of(f[0].at("transform_matrix_true")), w0 = matrix_of(f[0].at("transform_matrix_written"));
  EXPECT_TRUE(r.has_truth);
  // synth leaves scan 0 exact and register holds it fixed: the model stays in the truth's frame.
  EXPECT_LT((m.scans[0].world_from_color - t0).norm(), 1e-9);
  double worst_deg = 0, worst_m = 0, before_deg = 0, before_m = 0, ratio2 = 0;
  for (size_t k = 0; k < f.size(); ++k) {
    const Mat4d tk = matrix_of(f[k].at("transform_matrix_true")), wk = matrix_of(f[k].at("transform_matrix_written"));
    const auto [d, t] = relative_pose_error(m.scans[0].world_from_color, m.scans[k].world_from_color, t0, tk);
    const auto [db, tb] = relative_pose_error(w0, wk, t0, tk);
    const reg::ScanReport& sr = r.scans[k];
    // The report's own comparison with true_poses.json is the same measure.
    EXPECT_NEAR(sr.truth_after_deg, d, 1e-6) << "scan " << k;
    EXPECT_NEAR(sr.truth_after_m, t, 1e-9) << "scan " << k;
    EXPECT_NEAR(sr.truth_before_m, tb, 1e-9) << "scan " << k;
    std::printf("  scan %zu: before %.3f deg %.1f mm, after %.4f deg %.2f mm, reported 1-sigma %.4f deg %.2f mm\n", k,
                db, 1e3 * tb, d, 1e3 * t, sr.sigma_deg, 1e3 * sr.sigma_m);
    if (k > 0) {
      // The reported uncertainty must cover the error (the seeds' RMS of error / sigma is 0.9).
      EXPECT_LT(t, 3.5 * sr.sigma_m) << "scan " << k;
      EXPECT_LT(d, 3.5 * sr.sigma_deg) << "scan " << k;
      ratio2 += t * t / (sr.sigma_m * sr.sigma_m) / double(f.size() - 1);
    }
    worst_deg = std::max(worst_deg, d), worst_m = std::max(worst_m, t);
    before_deg = std::max(before_deg, db), before_m = std::max(before_m, tb);
  }
  std::printf("synth (%s depth, noise + beam): worst pose error relative to scan 0: before %.3f deg %.1f mm, after %.4f deg %.2f mm\n",
              type == DepthType::Z ? "z" : "range", before_deg, 1e3 * before_m, worst_deg, 1e3 * worst_m);
  EXPECT_LT(worst_deg, 0.1);
  EXPECT_LT(worst_m, max_m);
  // ... and not be inflated: errors that sit far inside it would make it useless.
  std::printf("RMS of translation error / reported sigma: %.2f\n", std::sqrt(ratio2));
  EXPECT_GT(std::sqrt(ratio2), 0.2);
  if (type == DepthType::Z) {
    // Named by its transforms.json, the dataset is compared with the same truth (it was skipped).
    const reg::RegisterReport by_file = reg::register_dataset(dir / "in" / "transforms.json", dir / "out1", ro);
    EXPECT_TRUE(by_file.has_truth);
    // A true_poses.json that does not parse is only a skipped check, not an error.
    std::ofstream(dir / "in" / "true_poses.json") << "{\"frames\": [";
    const reg::RegisterReport again = reg::register_dataset(dir / "in", dir / "out2", ro);
    EXPECT_TRUE(again.refined) << again.message;
    EXPECT_FALSE(again.has_truth);
  }
}

// `texel synth --seed SEED --pose-error DEG,M --test-views 0` of the built-in room, with what
// `edit` changes, into DIR/in; returns DIR.
fs::path synth_room(uint64_t seed, double deg, double m, const std::function<void(synth::SynthOptions&)>& edit = {}) {
  const fs::path dir = temp_dir();
  synth::SynthOptions o;
  o.seed = seed;
  o.test_views = 0;
  o.pose_error_deg = deg;
  o.pose_error_m = m;
  if (edit) edit(o);
  synth::synthesize(o, dir / "in");
  return dir;
}

// `texel synth --scene SCENE --seed SEED --pose-error 1,0.02` into DIR/in; returns DIR. `all`:
// scan 0 (the fixed one) gets the error too.
fs::path synth_with_pose_error(const fs::path& scene, uint64_t seed, bool all = false) {
  return synth_room(seed, 1, 0.02, [&](synth::SynthOptions& o) {
    o.scene = scene;
    o.pose_error_all = all;
  });
}

}  // namespace

TEST(RegisterSynth, RangeDepth) { check_synth(DepthType::Range); }
TEST(RegisterSynth, ZDepth) { check_synth(DepthType::Z); }
// 640x480 grids at stride 4 (sources every 4th sample, targets every 2nd): a smoothing window as
// wide as the stride once rejected every point near an edge and let pairs slide (7.5 degrees /
// 275 mm on 10 scans, 1.77 degrees / 53 mm on these 6). The translation error left is noise along
// the ring's weak direction: 1.0-3.5 mm over the seeds, scan counts and strides measured
// (docs/REGISTER.md), hence 4 mm here; the automatic stride (2 at 640x480) gives 1.6-2.2 mm.
TEST(RegisterSynth, Vga640x480GridsAtStride4) { check_synth(DepthType::Range, 640, 480, 6, 0.004, 4); }

// Out of --max-iterations while still moving, the joint step's last move was never weighed: on
// 7-Scenes, whose joint cost rises from the pose graph's solution, the poses go back to that
// solution (they kept the last step's, of a higher cost) and the report says so, with no slide warning.
TEST(RegisterReal, OutOfIterationsTheLowestCostIsKept) {
  TexelModel m = load_dataset(data_dir() / "7scenes-redkitchen-20");
  m.scans.resize(10);
  m.finalize();
  reg::RegisterOptions ro;
  ro.stride = 4;
  ro.max_iterations = 2;
  const reg::RegisterReport r = reg::register_model(m, ro);
  const std::string text = reg::format_report(r);
  std::fputs(text.c_str(), stdout);
  ASSERT_TRUE(r.refined) << r.message;
  EXPECT_EQ(r.joint_iterations, 2);
  EXPECT_TRUE(r.joint_stalled);
  EXPECT_EQ(r.joint_best_iteration, 0);
  EXPECT_LT(r.joint_moved_m, 1e-12) << "the pose graph's solution";
  EXPECT_NE(text.find("its poses went back"), std::string::npos);
  EXPECT_EQ(text.find("had not converged"), std::string::npos);
}

// The anchor of the BoxTextured scans sees one face of the box, so the others can slide along it:
// the checks at the input poses pass (noise ratio 1.10), the refined poses are 60-85 mm off, and
// the joint step is still moving 0.6 mm per iteration at its limit. The report must say so rather
// than hand out a millimetre 1-sigma as if it held (docs/REGISTER.md "Uncertainty").
TEST(RegisterSynth, ASlideAlongAOneFaceAnchorIsFlagged) {
  const fs::path dir = synth_with_pose_error(data_dir() / "gltf-boxtextured", 1);
  const reg::RegisterReport r = reg::register_dataset(dir / "in", dir / "out", reg::RegisterOptions{});
  const std::string text = reg::format_report(r);
  std::fputs(text.c_str(), stdout);
  if (!r.refined) GTEST_SKIP() << "caught as degenerate before refinement: " << r.message;
  EXPECT_FALSE(r.joint_converged);
  EXPECT_NE(text.find("had not converged"), std::string::npos);
}

// The WaterBottle glTF (its geometry in tests/data, with a small texture) is nearly a surface of
// revolution: its turn about the axis is held only by the cap and the shoulder. Seed 1 passes the
// degeneracy checks at the input poses (eigenvalue ratios 0.015-0.029) and used to be "refined"
// into a wrong minimum with a lower loss: a 90-degree, 0.7 m turn with scan 0 perturbed too (the
// divergence check, a pair that loses its overlap, caught that one), 7.5 degrees / 61 mm with scan
// 0 exact (every pair kept half its overlap). The joint step then moves scans by 4-10 finest
// correspondence gates from the pose graph's solution (rooms and captures: 0.02-0.2), which now
// stops it, poses unchanged. (Since session 20 such a move gets one more round from the joint
// solution, which from a large input error brings a room home; the bottle moves again, and with
// scan 0 perturbed its round ends in the divergence check instead.)
TEST(RegisterSynth, ASurfaceOfRevolutionIsNotRefinedIntoAWrongMinimum) {
  for (const bool all : {false, true}) {
    const fs::path dir = synth_with_pose_error(data_dir() / "gltf-waterbottle-geometry", 1, all);
    const reg::RegisterReport r = reg::register_dataset(dir / "in", dir / "out", reg::RegisterOptions{});
    std::fputs(reg::format_report(r).c_str(), stdout);
    EXPECT_FALSE(r.refined) << "scan 0 perturbed: " << all;
    EXPECT_TRUE(r.message.find("correspondence gate") != std::string::npos ||
                (all && r.message.find("the refinement diverged") != std::string::npos))
        << r.message;
    const TexelModel in = load_dataset(dir / "in"), out = load_dataset(dir / "out");
    ASSERT_EQ(in.scans.size(), out.scans.size());
    for (size_t k = 0; k < in.scans.size(); ++k)
      EXPECT_LT((in.scans[k].world_from_color - out.scans[k].world_from_color).norm(), 1e-9) << k;
  }
}

// A scan read at 1e7 times its depth (a wrong depth_unit_scale_factor: tens of thousands of km
// away) overlaps nothing and stays unchanged; it must not pull the internal frame and the
// rotation scale away from the others, which refine as without it (before the fix: scan 1 left
// at its 1 degree error, "refined" by 0.000004 degrees).
TEST(RegisterSynth, AScanFarFromTheRestDoesNotSkewTheOthers) {
  const fs::path dir = synth_room(3, 1, 0.02, [](synth::SynthOptions& o) { o.scans = 3; });
  json j = json::parse(read_file(dir / "in" / "transforms.json"));
  j["frames"][2]["depth_unit_scale_factor"] = 1e7;
  write_file_atomic(dir / "in" / "transforms.json", j.dump());
  const reg::RegisterReport r = reg::register_dataset(dir / "in", dir / "out", reg::RegisterOptions{});
  std::fputs(reg::format_report(r).c_str(), stdout);
  ASSERT_TRUE(r.refined) << r.message;
  ASSERT_TRUE(r.has_truth);
  EXPECT_LT(r.scans[1].truth_after_deg, 0.1);
  EXPECT_LT(r.scans[1].truth_after_m, 0.005);
  EXPECT_FALSE(r.scans[2].refined);
}

// 16 scans of a ring, every pair overlapping (120 pairs): with --max-neighbours 6 each scan keeps
// its 3 pairs of largest overlap and 3 spread over the rest, about half the pairs, and the poses
// are about as good as with every pair (40 scans of 160x120: 302 of 780 pairs, RMS error 1.38
// mm against 1.35, a third of the time; docs/REGISTER.md "Many scans").
TEST(RegisterSynth, ManyScansRegisterWithAFewNeighboursEach) {
  const fs::path dir = synth_room(3, 1, 0.02, [](synth::SynthOptions& o) {
    o.scans = 16;
    o.depth_w = o.color_w = 80;
    o.depth_h = o.color_h = 60;
  });
  auto rms_error = [](const reg::RegisterReport& r) {
    double sum = 0;
    for (size_t k = 1; k < r.scans.size(); ++k) sum += r.scans[k].truth_after_m * r.scans[k].truth_after_m;
    return std::sqrt(sum / double(r.scans.size() - 1));
  };
  reg::RegisterOptions ro;
  ro.max_neighbours = 0;
  const reg::RegisterReport all = reg::register_dataset(dir / "in", dir / "all", ro);
  ro.max_neighbours = 6;
  const reg::RegisterReport few = reg::register_dataset(dir / "in", dir / "few", ro);
  std::fputs(reg::format_report(few).c_str(), stdout);
  ASSERT_TRUE(all.refined) << all.message;
  ASSERT_TRUE(few.refined) << few.message;
  ASSERT_TRUE(few.has_truth);
  EXPECT_EQ(all.pairs.size(), 120u);
  EXPECT_EQ(few.pairs.size() + few.pairs_left_out, 120u);
  EXPECT_EQ(all.pairs_left_out, 0u);
  EXPECT_LT(few.pairs.size(), 80u);
  EXPECT_GE(few.pairs.size(), 16u * 6 / 2);
  std::printf("16 scans: every pair (%zu) %.2f mm RMS error, %.1f s; 6 neighbours (%zu pairs) %.2f mm, %.1f s\n",
              all.pairs.size(), 1e3 * rms_error(all), all.seconds, few.pairs.size(), 1e3 * rms_error(few), few.seconds);
  EXPECT_LT(rms_error(few), 1.25 * rms_error(all));
  for (size_t k = 1; k < few.scans.size(); ++k) {
    EXPECT_TRUE(few.scans[k].refined) << "scan " << k;
    EXPECT_LT(few.scans[k].truth_after_deg, 0.3) << "scan " << k;  // 1 degree before; 80x60 is coarse
  }
}

// From a rough alignment, 7 degrees / 15 cm on every scan but the anchor, some pairwise ICPs stop
// short and the pose graph leaves a scan 170 mm off, which the joint step brings home: a move
// beyond the correspondence gate, once refused as a scan the overlap does not hold. One more round
// from the joint solution refines it (seed 1: 0.042 degrees / 2.7 mm, as from 1 degree / 2 cm;
// seeds 2 and 4 likewise; at seed 3 scan 4 overlaps no other scan at these input poses and is
// kept unchanged, with a warning).
TEST(RegisterSynth, ARoughAlignmentIsRefinedInASecondRound) {
  const fs::path dir = synth_room(1, 7, 0.15);
  const reg::RegisterReport r = reg::register_dataset(dir / "in", dir / "out", reg::RegisterOptions{});
  std::fputs(reg::format_report(r).c_str(), stdout);
  ASSERT_TRUE(r.refined) << r.message;
  ASSERT_TRUE(r.has_truth);
  for (size_t k = 1; k < r.scans.size(); ++k) {
    EXPECT_GT(r.scans[k].truth_before_deg, 6.9) << "scan " << k;
    EXPECT_LT(r.scans[k].truth_after_deg, 0.1) << "scan " << k;
    EXPECT_LT(r.scans[k].truth_after_m, 0.003) << "scan " << k;
  }
}

// Random dropout (20 % of the returns lost) leaves holes next to most points; a hole the surface
// continues past is not an edge, so the scans still register (it used to end "no scan overlaps
// the fixed scan": 83 % of the points had a hole among their neighbours and were dropped as
// boundaries). Seed 3: 0.065 degrees / 2.3 mm (1.9 mm without dropout). At 90 % the points are
// too sparse to match, and the message says why rather than only that nothing overlaps.
TEST(RegisterSynth, DropoutHolesAreNotEdges) {
  for (const double dropout : {0.2, 0.9}) {
    const fs::path dir = synth_room(3, 1, 0.02, [&](synth::SynthOptions& o) { o.ladar.dropout = dropout; });
    const reg::RegisterReport r = reg::register_dataset(dir / "in", dir / "out", reg::RegisterOptions{});
    std::printf("dropout %.1f: %s\n", dropout, r.refined ? "refined" : r.message.c_str());
    if (dropout > 0.5) {
      EXPECT_FALSE(r.refined);
      EXPECT_NE(r.message.find("on a boundary, crease or second surface"), std::string::npos) << r.message;
      continue;
    }
    ASSERT_TRUE(r.refined) << r.message;
    ASSERT_TRUE(r.has_truth);
    EXPECT_EQ(r.pairs.size(), 15u);
    for (size_t k = 1; k < r.scans.size(); ++k) {
      std::printf("  scan %zu: %.4f deg %.2f mm (1-sigma %.2f mm)\n", k, r.scans[k].truth_after_deg,
                  1e3 * r.scans[k].truth_after_m, 1e3 * r.scans[k].sigma_m);
      EXPECT_LT(r.scans[k].truth_after_deg, 0.1) << "scan " << k;
      EXPECT_LT(r.scans[k].truth_after_m, 0.003) << "scan " << k;
    }
  }
}

// The "the same files, new poses": a native input's files are copied as they are (a
// 16-bit PNG depth stays that PNG, bit for bit), and its transforms.json changes only in the poses,
// the pose each frame came in with (every frame) and the register record.
TEST(RegisterSynth, ANativeInputKeepsItsFiles) {
  const fs::path dir = synth_room(2, 1, 0.02, [](synth::SynthOptions& o) {
    o.scans = 3;
    o.depth_w = 80, o.depth_h = 60, o.color_w = 80, o.color_h = 60;
    o.depth_format = synth::DepthFormat::Png16;
    o.depth_type = DepthType::Z;
    o.test_views = 1;
  });
  // A folder linked inside the dataset (images -> images_2, a nerfstudio habit) is copied under
  // the name transforms.json uses.
  fs::rename(dir / "in" / "images", dir / "in" / "images_2");
  fs::create_directory_symlink("images_2", dir / "in" / "images");
  const reg::RegisterReport r = reg::register_dataset(dir / "in", dir / "out", reg::RegisterOptions{});
  ASSERT_TRUE(r.refined) << r.message;
  EXPECT_TRUE(fs::is_directory(dir / "out" / "images"));
  EXPECT_FALSE(fs::exists(dir / "out" / "images_2"));
  size_t compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir / "in", fs::directory_options::follow_directory_symlink)) {
    if (e.path().parent_path().filename() == "images_2") continue;  // seen through the link
    if (!e.is_regular_file() || e.path().filename() == "transforms.json") continue;
    const fs::path rel = e.path().lexically_relative(dir / "in");
    ASSERT_TRUE(fs::exists(dir / "out" / rel)) << rel;
    EXPECT_EQ(read_file(e.path()), read_file(dir / "out" / rel)) << rel;
    ++compared;
  }
  EXPECT_GE(compared, 3u * 2 + 3);  // colour and depth per scan, the test view, true_poses.json
  const json a = json::parse(read_file(dir / "in" / "transforms.json"));
  const json b = json::parse(read_file(dir / "out" / "transforms.json"));
  ASSERT_EQ(a.at("frames").size(), b.at("frames").size());
  for (size_t k = 0; k < a.at("frames").size(); ++k) {
    json fa = a.at("frames")[k], fb = b.at("frames")[k];
    EXPECT_EQ(fb.at("texel_transform_matrix_before"), fa.at("transform_matrix")) << k;
    if (k > 0) {
      EXPECT_NE(fb.at("transform_matrix"), fa.at("transform_matrix")) << k;
    }
    for (const char* key : {"transform_matrix", "texel_transform_matrix_before"}) fa.erase(key), fb.erase(key);
    EXPECT_EQ(fa, fb) << k;
  }
  EXPECT_TRUE(b.at("texel_register").at("refined").get<bool>());
  const TexelModel m = load_dataset(dir / "out");
  EXPECT_EQ(m.scans.size(), 3u);
  EXPECT_EQ(m.test_views.size(), 1u);
  // A file named by an absolute path would still point into the input: converted instead.
  json abs = a;
  abs["frames"][0]["file_path"] = fs::absolute(dir / "in" / abs["frames"][0]["file_path"].get<std::string>()).string();
  std::ofstream(dir / "in" / "transforms.json") << abs.dump();
  ASSERT_TRUE(reg::register_dataset(dir / "in", dir / "out2", reg::RegisterOptions{}).refined);
  EXPECT_EQ(read_file(dir / "out2" / "transforms.json").find(fs::absolute(dir / "in").string()), std::string::npos);
  EXPECT_EQ(load_dataset(dir / "out2").scans.size(), 3u);
}

TEST(RegisterReal, SevenScenesIsNotMadeWorse) {
  TexelModel m = load_dataset(data_dir() / "7scenes-redkitchen-20");
  if (sanitize_run()) {  // the first 10 frames (42 pairs, not 153): one held-out view, still refined
    m.scans.resize(10);
    m.finalize();
  }
  eval::EvalOptions eo;
  eo.protocol = eval::Protocol::LeaveOneOut;
  eo.modes = {render::Mode::Blend};
  eo.images = false;
  eo.every = 10;  // 2 of the 20 frames held out: the two evaluations dominate the run time
  const eval::EvalReport before = eval::evaluate(m, eo, {});
  reg::RegisterOptions ro;
  ro.stride = 4;  // 60 s here; the automatic stride (2) takes 170 s for the same +1.1 dB (docs/REGISTER.md)
  const reg::RegisterReport r = reg::register_model(m, ro);
  const std::string text = reg::format_report(r);
  std::fputs(text.c_str(), stdout);
  // Its joint step's cost rises from the pose graph's solution while its moves shrink (0.02 mm at
  // the last): the report says the poses went back, and warns of no slide (it did, of the moves undone).
  if (r.joint_stalled) {
    EXPECT_NE(text.find("its poses went back"), std::string::npos);
  }
  EXPECT_EQ(text.find("had not converged"), std::string::npos);
  if (sanitize_run()) {  // the 10 frames do overlap: not a vacuous pass
    EXPECT_TRUE(r.refined) << r.message;
  }
  const eval::EvalReport after = r.refined ? eval::evaluate(m, eo, {}) : before;  // unchanged poses
  ASSERT_EQ(before.summary.size(), 1u);
  ASSERT_EQ(after.summary.size(), 1u);
  std::printf("7-Scenes redkitchen (%zu frames), leave-one-out blend PSNR: before %.3f dB, after %.3f dB (%+.3f), %s\n",
              m.scans.size(), before.summary[0].psnr, after.summary[0].psnr, after.summary[0].psnr - before.summary[0].psnr,
              r.refined ? "refined" : r.message.c_str());
  EXPECT_GE(after.summary[0].psnr, before.summary[0].psnr - 1e-9);
}
