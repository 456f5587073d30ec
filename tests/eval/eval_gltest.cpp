// `texel eval` closing the loop: a synthetic scene (fixed seed) rendered at its ground-truth views,
// the report's contents, leave-one-out on a real capture, the ablation table.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "support/test_support.h"
#include "texel/eval/evaluate.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"
#include "texel/synth/synthesize.h"

using namespace texel;
using namespace texel::test;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The built-in scene, 6 scans, 3 test views, the default sensor (noise and beam on), seed 7.
const fs::path& synthetic_dataset() {
  static const fs::path dir = [] {
    const fs::path d = temp_dir("eval-synth") / "ds";
    synth::SynthOptions o;
    o.seed = 7;
    synth::synthesize(o, d);
    return d;
  }();
  return dir;
}

// Exact depth (no noise, no beam) at the given sizes: what the renderer reproduces best.
synth::SynthOptions exact_sensor(uint64_t seed, int color_w, int color_h, int test_w, int test_h) {
  synth::SynthOptions s;
  s.seed = seed;
  s.ladar.sigma0 = s.ladar.sigma1 = 0;
  s.ladar.beam_sigma = 0;
  s.color_w = color_w;
  s.color_h = color_h;
  s.depth_w = color_w / 2;  // the ladar at half the camera's resolution
  s.depth_h = color_h / 2;
  s.test_w = test_w;
  s.test_h = test_h;
  return s;
}

const eval::ModeSummary& summary_of(const eval::EvalReport& r, const std::string& mode) {
  for (const auto& s : r.summary)
    if (s.mode == mode) return s;
  throw std::runtime_error("no summary for " + mode);
}

}  // namespace

TEST(Eval, BestOrBlendBeatsDefaultOnASyntheticScene) {
  const TexelModel m = load_dataset(synthetic_dataset());
  eval::EvalOptions o;
  o.images = false;
  const eval::EvalReport r = eval::evaluate(m, o, {});
  ASSERT_EQ(r.protocol, eval::Protocol::TestViews);
  ASSERT_EQ(r.views.size(), 9u);  // 3 views x 3 modes
  const double def = summary_of(r, "default").psnr, best = summary_of(r, "best").psnr,
               blend = summary_of(r, "blend").psnr;
  std::printf("synthetic room, seed 7: default %.2f dB, best %.2f dB (%+.2f), blend %.2f dB (%+.2f)\n", def, best,
              best - def, blend, blend - def);
  EXPECT_GE(std::max(best, blend), def + 2.0);
  // The depth of the surface shown (DESIGN.md §4 "Depth"): best's winner and blend's weighted mean
  // against default's front, the nearest of the noisy scans, biased towards the eye.
  const eval::ModeSummary &sd = summary_of(r, "default"), &sb = summary_of(r, "best"), &sl = summary_of(r, "blend");
  std::printf("depth mean abs error / within 1 %%: default %.1f mm / %.3f, best %.1f mm / %.3f, blend %.1f mm / %.3f\n",
              1e3 * sd.depth_mae, sd.depth_inliers, 1e3 * sb.depth_mae, sb.depth_inliers, 1e3 * sl.depth_mae,
              sl.depth_inliers);
  EXPECT_LT(sb.depth_mae, 0.85 * sd.depth_mae);
  EXPECT_LT(sl.depth_mae, 0.8 * sd.depth_mae);
  EXPECT_GT(sl.depth_inliers, sd.depth_inliers + 0.05);
  for (const auto& v : r.views) {
    EXPECT_GT(v.coverage, 0.98) << v.view << " " << v.mode;
    EXPECT_GT(v.ssim, 0.5) << v.view << " " << v.mode;
    EXPECT_LT(v.ssim, 1.0) << v.view << " " << v.mode;
  }
}

TEST(Eval, CliWritesTheReport) {
  const fs::path out = temp_dir() / "report";
  const auto r = run_cli("eval " + shell_quote(synthetic_dataset().string()) + " --modes default,blend --samples 1 --out " +
                         shell_quote(out.string()));
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream f(out / "report.json");
  ASSERT_TRUE(f) << "no report.json";
  const json j = json::parse(f);
  ASSERT_EQ(j.at("views").size(), 6u);
  for (const json& v : j.at("views")) {
    for (const char* key : {"view", "mode", "psnr", "ssim", "coverage", "image", "gt"}) EXPECT_TRUE(v.contains(key)) << key;
    EXPECT_TRUE(fs::exists(out / v.at("image").get<std::string>())) << v.at("image");
    const fs::path gt = v.at("gt").get<std::string>();
    EXPECT_TRUE(gt.is_absolute()) << gt;
    EXPECT_TRUE(fs::exists(gt)) << gt;
  }
  for (const char* mode : {"default", "blend"})
    for (const char* key : {"psnr", "ssim", "coverage"}) EXPECT_TRUE(j.at("summary").at(mode).contains(key)) << mode << key;
  EXPECT_EQ(j.at("options").at("render").at("samples"), 1);
  EXPECT_FALSE(j.at("texel_version").get<std::string>().empty());
  EXPECT_FALSE(j.at("gl_renderer").get<std::string>().empty());
  EXPECT_NE(j.at("metrics").at("ssim").get<std::string>().find("11x11"), std::string::npos);
  std::ifstream md(out / "report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(text.find("| blend |"), std::string::npos) << text.substr(0, 400);
  int compare = 0, heat = 0;
  for (const auto& e : fs::directory_iterator(out / "views")) {
    const std::string n = e.path().filename().string();
    compare += n.find("_compare.png") != std::string::npos;
    heat += n.find("_error.png") != std::string::npos;
  }
  EXPECT_EQ(compare, 3);  // one side-by-side per view
  EXPECT_EQ(heat, 6);     // one heat-map per view and mode
  // Nothing but the finished folder: no temporary left beside it.
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    EXPECT_EQ(e.path().filename(), "report") << "left behind: " << e.path();
}

TEST(Eval, AblationTabulatesEveryTerm) {
  TexelModel m = load_dataset(synthetic_dataset());
  eval::EvalOptions o;
  o.images = false;
  o.ablate = true;
  o.every = 3;  // one view is enough to see the table
  o.render.samples = 1;
  o.modes = {render::Mode::Best, render::Mode::Blend};
  const eval::EvalReport r = eval::evaluate(m, o, {});
  ASSERT_EQ(r.ablation.size(), 10u);  // per mode: all terms on, then each of the 4 off
  int off = 0;
  for (const auto& row : r.ablation) {
    off += row.term.find(" off") != std::string::npos;
    std::printf("ablate %-6s %-22s %+.2f dB\n", row.mode.c_str(), row.term.c_str(), row.delta_psnr);
    EXPECT_TRUE(std::isfinite(row.delta_psnr));
  }
  EXPECT_EQ(off, 8);
  const std::string md = eval::report_markdown(r);
  EXPECT_NE(md.find("blation"), std::string::npos);

  // A term already off as given is not "switched off" again, and the baseline says so.
  o.render.reliability.alpha = 0;
  o.modes = {render::Mode::Blend};
  const eval::EvalReport given = eval::evaluate(m, o, {});
  ASSERT_EQ(given.ablation.size(), 4u);
  EXPECT_EQ(given.ablation[0].term, "none (alpha off as given)");
  for (const auto& row : given.ablation) EXPECT_EQ(row.term.find("alpha (normal accuracy) off"), std::string::npos) << row.term;
}

TEST(Eval, LeaveOneOutOnTheRealCapture) {
  TexelModel m = load_dataset(data_dir() / "open3d-icl-livingroom-5");
  eval::EvalOptions o;
  o.images = false;
  o.protocol = eval::Protocol::LeaveOneOut;
  o.every = 2;
  o.render.samples = 1;
  o.modes = {render::Mode::Default, render::Mode::Blend};
  const eval::EvalReport r = eval::evaluate(m, o, {});
  ASSERT_EQ(r.views.size(), 6u);  // scans 0, 2, 4 in two modes
  for (const auto& v : r.views) {
    std::printf("%s %s: PSNR %.2f dB, coverage %.3f\n", v.view.c_str(), v.mode.c_str(), v.psnr, v.coverage);
    EXPECT_GT(v.psnr, 15) << v.view;
    EXPECT_GT(v.coverage, 0.5) << v.view;
  }
}

// A range-only capture (the bunny: grey 2x2 placeholders) has no colour to compare with: refused.
TEST(Eval, LeaveOneOutWithoutColourImagesIsRefused) {
  const auto r = run_cli("eval " + shell_quote((data_dir() / "stanford-bunny-range").string()) + " --samples 1");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("colour image"), std::string::npos) << r.err;
  // One error line; the sample's bun.conf (as distributed) also lists the 7 scans the subset lacks,
  // which the importer warns about in one line.
  EXPECT_LE(std::count(r.err.begin(), r.err.end(), '\n'), 2) << r.err;
  EXPECT_EQ(r.err.find("error:"), r.err.rfind("error:")) << r.err;
  // Converted, the placeholders are files, and still placeholders (sweep 26: eval scored renders
  // against the grey, 5.6 dB, without a word).
  const fs::path converted = temp_dir() / "bunny";
  ASSERT_EQ(run_cli("convert " + shell_quote((data_dir() / "stanford-bunny-range").string()) + " " +
                    shell_quote(converted.string())).code, 0);
  const auto c = run_cli("eval " + shell_quote(converted.string()) + " --samples 1");
  EXPECT_EQ(c.code, 1) << c.err;
  EXPECT_NE(c.err.find("nothing to evaluate"), std::string::npos) << c.err;
}

TEST(Eval, NoiseFreeBlendReproducesTheTestViews) {
  // Exact depth (no noise, no beam). The scans' cameras sample at twice the test views' resolution:
  // at equal resolution each texture is resampled once more than the truth, which alone costs the
  // built-in room's near-Nyquist textures about 7 dB (23 dB measured), whatever the ranking.
  const fs::path d = temp_dir() / "exact";
  synth::synthesize(exact_sensor(3, 640, 480, 320, 240), d);
  eval::EvalOptions o;
  o.images = false;
  o.modes = {render::Mode::Blend};
  const eval::EvalReport r = eval::evaluate(load_dataset(d), o, {});
  const double blend = summary_of(r, "blend").psnr;
  std::printf("noise-free blend: %.2f dB mean PSNR over %zu test views\n", blend, r.views.size());
  EXPECT_GE(blend, 30.0);
  // The geometry too: the rendered z against the views' true z (depth_test/*.exr). Exact
  // ranges leave only the depth edges, where a pixel straddles two surfaces, off by more than 1 %.
  const eval::ModeSummary& s = summary_of(r, "blend");
  std::printf("noise-free blend depth: mean abs %.2f mm, RMS %.2f mm, %.4f within 1 %% (%zu views)\n", 1e3 * s.depth_mae,
              1e3 * s.depth_rmse, s.depth_inliers, s.depth_views);
  EXPECT_EQ(s.depth_views, r.views.size());
  EXPECT_LT(s.depth_mae, 0.01);
  EXPECT_GT(s.depth_inliers, 0.97);

  // A test view's mask_path limits what is compared: an all-zero mask leaves nothing to measure
  // in that view, and a mask of another size is refused when the dataset loads.
  json tt = json::parse(read_file(d / "transforms_test.json"));
  save_png(d / "images_test" / "none.png", ImageU8(320, 240, 1, 0));
  tt["frames"][0]["mask_path"] = "images_test/none.png";
  write_file_atomic(d / "transforms_test.json", tt.dump());
  const eval::EvalReport masked = eval::evaluate(load_dataset(d), o, {});
  ASSERT_EQ(masked.views.size(), r.views.size());
  EXPECT_TRUE(std::isnan(masked.views[0].psnr)) << masked.views[0].psnr;
  EXPECT_TRUE(std::isnan(masked.views[0].depth_inliers));
  EXPECT_DOUBLE_EQ(masked.views[1].psnr, r.views[1].psnr);
  // The same truth as range along each pixel's ray ("depth_type": "range") measures the same.
  tt["frames"][0].erase("mask_path");
  const std::string z_rel = tt["frames"][1]["depth_file_path"].get<std::string>();
  ImageF range = load_depth(d / z_rel, 1.0).values;
  const Intrinsics k1 = load_dataset(d).test_views[1].intrinsics;  // a copy: the model is a temporary
  for (int v = 0; v < range.h; ++v)
    for (int u = 0; u < range.w; ++u)
      if (range.at(u, v) > 0) range.at(u, v) = static_cast<float>(z_to_range(k1, u, v, range.at(u, v)));
  save_exr(d / "depth_test" / "range.exr", range);
  tt["frames"][1]["depth_file_path"] = "depth_test/range.exr";
  tt["frames"][1]["depth_type"] = "range";
  write_file_atomic(d / "transforms_test.json", tt.dump());
  const eval::EvalReport ranged = eval::evaluate(load_dataset(d), o, {});
  EXPECT_NEAR(ranged.views[1].depth_mae, r.views[1].depth_mae, 1e-4);
  EXPECT_NEAR(ranged.views[1].depth_inliers, r.views[1].depth_inliers, 1e-3);
  save_png(d / "images_test" / "none.png", ImageU8(32, 24, 1, 0));
  tt["frames"][0]["mask_path"] = "images_test/none.png";
  write_file_atomic(d / "transforms_test.json", tt.dump());
  try {
    (void)load_dataset(d);
    ADD_FAILURE() << "a mask of the wrong size was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("none.png: mask is 32x24 but test_000.png is 320x240"), std::string::npos) << e.what();
  }
}

TEST(Eval, DemoCommandWritesPictureReportAndTable) {
  // A folder output's missing parents are made, for demo as for synth (a file output's folder must
  // exist: check_output_file).
  const fs::path base = temp_dir();
  const fs::path out = base / "new" / "demo";
  const auto r = run_cli("demo --out " + shell_quote(out.string()));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto synth = run_cli("synth --scans 1 --test-views 0 --color-size 32x24 --depth-size 16x12 --out " +
                             shell_quote((base / "new2" / "s").string()));
  EXPECT_EQ(synth.code, 0) << synth.err;
  EXPECT_TRUE(fs::exists(base / "new2" / "s" / "transforms.json"));
  for (const char* mode : {"default", "scan-id", "reliability", "best", "blend"})
    EXPECT_NE(r.out.find(mode), std::string::npos) << mode << " missing from the table:\n" << r.out;
  EXPECT_TRUE(fs::exists(out / "demo.png"));
  EXPECT_TRUE(fs::exists(out / "eval" / "report.json"));
  EXPECT_TRUE(fs::exists(out / "scene" / "transforms_test.json"));
  const ImageU8 pic = load_color(out / "demo.png");
  EXPECT_EQ(pic.w, 6 * 320 + 5 * 4) << "ground truth + 5 modes side by side";  // panel width 320
  // The folder is staged whole and renamed into place: its report names the final files.
  const json rep = json::parse(read_file(out / "eval" / "report.json"));
  EXPECT_EQ(rep.dump().find(".tmp-"), std::string::npos) << rep.dump();
  EXPECT_EQ(fs::weakly_canonical(rep.at("dataset").get<std::string>()), fs::weakly_canonical(out / "scene"));
  EXPECT_TRUE(fs::exists(rep.at("views").at(0).at("gt").get<std::string>())) << rep.at("views").at(0).dump();
  // The folder is replaced whole: one that only holds a scene/ (a user's project) is refused.
  fs::create_directories(base / "project" / "scene");
  std::ofstream(base / "project" / "notes.txt") << "mine";
  const auto refused = run_cli("demo --out " + shell_quote((base / "project").string()));
  EXPECT_EQ(refused.code, 1) << refused.err;
  EXPECT_NE(refused.err.find("holds no eval/report.json"), std::string::npos) << refused.err;
  EXPECT_TRUE(fs::exists(base / "project" / "notes.txt"));
}

TEST(Bench, JsonHasEveryModeWithRatios) {
  const auto r = run_cli("bench " + shell_quote(synthetic_dataset().string()) +
                         " --width 80 --height 60 --frames 1 --warmup 0 --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  for (const char* mode : {"default", "best", "blend"}) {
    const json& m = j.at("modes").at(mode);
    EXPECT_GT(m.at("frame_ms").get<double>(), 0) << mode;
    EXPECT_TRUE(m.at("compositors").is_object()) << mode;
    EXPECT_GT(m.at("ratio_to_default").get<double>(), 0) << mode;
  }
  EXPECT_DOUBLE_EQ(j.at("modes").at("default").at("ratio_to_default").get<double>(), 1.0);
}

// Modes are reported in --modes' order (text and JSON), not alphabetically; without default in
// --modes the ratios' hidden default run is printed too; xray's one figure is under "lists", which
// it always runs on.
TEST(Bench, ModesInTheirOrderAndTheRatiosDefaultShown) {
  const auto r = run_cli("bench " + shell_quote(synthetic_dataset().string()) +
                         " --width 80 --height 60 --frames 1 --warmup 0 --no-lod-compare --modes blend,xray,best --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::ordered_json::parse(r.out);
  std::vector<std::string> names;
  for (const auto& [name, m] : j.at("modes").items()) names.push_back(name);
  EXPECT_EQ(names, (std::vector<std::string>{"blend", "xray", "best"})) << j.at("modes").dump();
  const size_t blend = r.err.find("\nblend "), xray = r.err.find("\nxray "), best = r.err.find("\nbest ");
  ASSERT_NE(best, std::string::npos) << r.err;
  EXPECT_LT(blend, xray) << r.err;
  EXPECT_LT(xray, best) << r.err;
  const auto& x = j.at("modes").at("xray");
  EXPECT_EQ(x.at("compositor").get<std::string>(), "lists") << x.dump();
  EXPECT_TRUE(x.at("compositors").contains("lists")) << x.dump();
  EXPECT_FALSE(x.at("compositors").contains("none")) << x.dump();
  EXPECT_GT(x.at("lists").at("nodes_per_pixel").get<double>(), 0) << x.dump();
  const double default_ms = j.at("default_frame_ms").get<double>();
  const std::string line = fmt::format("\n{:<12} {:8.2f} ms  (not in --modes", "default", default_ms);
  EXPECT_NE(r.err.find(line), std::string::npos) << line << " not in:\n" << r.err;
  EXPECT_NEAR(j.at("modes").at("best").at("ratio_to_default").get<double>(),
              j.at("modes").at("best").at("frame_ms").get<double>() / default_ms, 1e-9);
}

TEST(Eval, ThroughALensTheRendersMatchTheDistortedTruth) {
  // synth's colour camera with barrel and tangential distortion: the scans' images and the test
  // views' truth through the lens. The renderer applies the test camera's lens to its eye, so blend
  // reproduces the truth about as well as without a lens; a pinhole eye (the test camera's
  // distortion dropped) is off by the lens at the image edges.
  const fs::path base = temp_dir("eval-lens");
  auto dataset = [&](const std::string& name, const Distortion& d) {
    const fs::path dir = base / name;
    synth::SynthOptions s = exact_sensor(5, 480, 360, 240, 180);
    s.distortion = d;
    synth::synthesize(s, dir);
    return dir;
  };
  const fs::path plain = dataset("plain", {}), lens = dataset("lens", Distortion{-0.2, 0.04, 0, 0, 0.003, -0.002});
  eval::EvalOptions o;
  o.images = false;
  o.modes = {render::Mode::Blend};
  const double psnr_plain = summary_of(eval::evaluate(load_dataset(plain), o, {}), "blend").psnr;
  const TexelModel lm = load_dataset(lens);
  ASSERT_TRUE(lm.test_views.at(0).intrinsics.distortion.any());
  ASSERT_TRUE(lm.scans.at(0).color_intrinsics.distortion.any());
  const double psnr_lens = summary_of(eval::evaluate(lm, o, {}), "blend").psnr;
  // The same dataset with a pinhole test camera.
  json tj = json::parse(std::ifstream(lens / "transforms_test.json"));
  tj["camera_model"] = "PINHOLE";
  std::ofstream(lens / "transforms_test.json") << tj.dump(2);
  const double psnr_pinhole_eye = summary_of(eval::evaluate(load_dataset(lens), o, {}), "blend").psnr;
  std::printf("noise-free blend: no lens %.2f dB, through the lens %.2f dB, pinhole eye on the lens's truth %.2f dB\n",
              psnr_plain, psnr_lens, psnr_pinhole_eye);
  // Not equal: the barrel lens spreads the same pixels over a wider field (less detail per degree
  // at the edges), and the ladar's grid covers that wider field at the same size.
  EXPECT_GE(psnr_lens, psnr_plain - 2.0);
  EXPECT_GE(psnr_lens, 27.0);
  EXPECT_GE(psnr_lens, psnr_pinhole_eye + 5.0);
}

// Sweep 15 (B4, B5): a view with no scan left to draw is left out, with a warning, rather than
// scored as an empty render; an evaluation that can measure no view at all is an error, and
// writes no report.
TEST(Eval, ViewsWithNothingToDrawOrMeasureAreNotScored) {
  const fs::path dir = temp_dir();
  synth::SynthOptions o = exact_sensor(3, 64, 48, 64, 48);
  o.scans = 2;
  o.test_views = 2;
  synth::synthesize(o, dir / "ds");
  const std::string ds = shell_quote((dir / "ds").string()), out = shell_quote((dir / "o").string());
  const auto loo = run_cli("eval " + ds + " --protocol leave-one-out --exclude-scan 0 --samples 1 --no-images --json --out " + out);
  ASSERT_EQ(loo.code, 0) << loo.err;
  EXPECT_NE(loo.err.find("1 view left out"), std::string::npos) << loo.err;
  const json j = json::parse(loo.out);
  for (const auto& v : j["views"]) EXPECT_EQ(v["view"].get<std::string>().rfind("scan:0", 0), 0u) << v.dump();
  // Every ground-truth view fully transparent: no mask, nothing to measure.
  for (const auto& e : fs::directory_iterator(dir / "ds" / "images_test")) save_png(e.path(), ImageU8(64, 48, 4, 0));
  const auto none = run_cli("eval " + ds + " --samples 1 --no-images --out " + shell_quote((dir / "o2").string()));
  EXPECT_EQ(none.code, 1) << none.err;
  EXPECT_NE(none.err.find("none of the 2 views could be measured"), std::string::npos) << none.err;
  EXPECT_FALSE(fs::exists(dir / "o2"));

  // --json that stdout cannot take (a full disk) fails the command before the report is put in
  // place, so no report is left that the run's exit status disowns.
  const std::string full = std::string(TEXEL_CLI) + " eval " + ds + " --protocol leave-one-out --samples 1 --no-images --json --out " +
                           shell_quote((dir / "o3").string()) + " >/dev/full 2>/dev/null";
  const int status = std::system(full.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_FALSE(fs::exists(dir / "o3"));
}
