// `texel synth` end to end on the built-in scene: reproducible bytes, scans that agree with the
// ground-truth views, a dataset that loads, true poses, the command line.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "support/test_support.h"
#include "synth/synth_support.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"

namespace fs = std::filesystem;
using namespace texel;
using namespace texel::synth;

namespace {

// Every file under dir (relative path -> bytes).
std::map<std::string, std::string> read_tree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = read_file(e.path());
  return files;
}

// Bilinear interpolation of a depth image at a continuous pixel position (centres at +0.5);
// nullopt when a neighbour has no value.
std::optional<double> bilinear(const ImageF& img, const Vec2d& p) {
  const double x = p.x() - 0.5, y = p.y() - 0.5;
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= img.w || y0 + 1 >= img.h) return std::nullopt;
  const double fx = x - x0, fy = y - y0;
  const double a = img.at(x0, y0), b = img.at(x0 + 1, y0), c = img.at(x0, y0 + 1), d = img.at(x0 + 1, y0 + 1);
  if (!(a > 0 && b > 0 && c > 0 && d > 0)) return std::nullopt;
  return (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy;
}

}  // namespace

TEST(SynthDataset, SameSeedSameBytesDifferentSeedDifferentNoise) {
  const auto dir = test::temp_dir();
  SynthOptions o = test::small_options();
  o.pose_error_deg = 1;
  o.pose_error_m = 0.01;
  synthesize(o, dir / "a");
  synthesize(o, dir / "b");
  o.seed = 2;
  synthesize(o, dir / "c");
  const auto a = read_tree(dir / "a"), b = read_tree(dir / "b"), c = read_tree(dir / "c");
  ASSERT_EQ(a.size(), 2u * 2 + 2u * 1 + 3 + 1);  // 2 scans (colour + depth), 1 test view, 3 JSON files, .texel-output
  for (const auto& [name, bytes] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    EXPECT_TRUE(bytes == b.at(name)) << name << " differs between two runs with the same seed";
  }
  EXPECT_EQ(a.size(), b.size());
  // Ring poses do not depend on the seed: the colour images match, the noisy depth does not.
  EXPECT_EQ(a.at("images/scan_000.png"), c.at("images/scan_000.png"));
  EXPECT_NE(a.at("depth/scan_000.exr"), c.at("depth/scan_000.exr"));
  EXPECT_NE(a.at("depth/scan_001.exr"), c.at("depth/scan_001.exr"));
  EXPECT_NE(a.at("true_poses.json"), c.at("true_poses.json"));  // different registration error
}

// Back-projected scan samples land on the ground-truth depth of the test views: the median
// z difference (over samples the view sees; occluded ones are outliers) is below the noise sigma.
TEST(SynthDataset, ScansAgreeWithGroundTruthViews) {
  const auto dir = test::temp_dir();
  SynthOptions o;
  o.scans = 3;
  o.test_views = 2;
  o.color_w = 160, o.color_h = 120, o.depth_w = 80, o.depth_h = 60;
  o.supersample = 2;
  synthesize(o, dir / "ds");
  const TexelModel model = load_dataset(dir / "ds");
  ASSERT_EQ(model.scans.size(), 3u);
  ASSERT_EQ(model.test_views.size(), 2u);
  for (const CameraView& tv : model.test_views) {
    const DepthImage gz = load_depth(tv.depth_path, tv.depth_scale);
    const ImageU8 rgba = load_color(tv.color_path, true);
    size_t covered = 0;
    for (int i = 0; i < rgba.w * rgba.h; ++i) covered += rgba.data[4 * static_cast<size_t>(i) + 3] == 255;
    EXPECT_GT(covered, 0.9 * rgba.w * rgba.h) << "the room fills the view";
    const Mat4d camera_from_world = tv.world_from_camera.inverse();
    std::vector<double> err, ranges;
    for (const TexelImage& s : model.scans)
      for (int v = 0; v < s.grid.h; ++v)
        for (int u = 0; u < s.grid.w; ++u) {
          if (!s.valid(u, v)) continue;
          const Vec3d p = (camera_from_world * s.point_world(u, v).homogeneous()).head<3>();
          const auto px = tv.intrinsics.project(p);
          if (!px) continue;
          const auto z = bilinear(gz.values, *px);
          if (!z) continue;
          err.push_back(std::abs(-p.z() - *z));
          ranges.push_back(s.range[s.index(u, v)]);
        }
    ASSERT_GT(err.size(), 1000u);
    std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
    std::nth_element(ranges.begin(), ranges.begin() + ranges.size() / 2, ranges.end());
    const double r = ranges[ranges.size() / 2], sigma = o.ladar.sigma0 + o.ladar.sigma1 * r * r;
    std::printf("%s: median |z error| %.4f m over %zu samples, noise sigma at median range %.2f m: %.4f m\n",
                tv.name.c_str(), err[err.size() / 2], err.size(), r, sigma);
    EXPECT_LT(err[err.size() / 2], sigma);
  }
}

TEST(SynthDataset, TruePosesRecordRegistrationError) {
  const auto dir = test::temp_dir();
  SynthOptions o = test::small_options();
  o.scans = 3;
  o.pose_error_deg = 2;
  o.pose_error_m = 0.03;
  synthesize(o, dir / "ds");
  const auto truth = nlohmann::json::parse(read_file(dir / "ds" / "true_poses.json"));
  const auto scans = nlohmann::json::parse(read_file(dir / "ds" / "transforms.json"));
  ASSERT_EQ(truth["frames"].size(), 3u);
  auto mat = [](const nlohmann::json& j) {
    Mat4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = j[r][c].get<double>();
    return m;
  };
  // Scan 0, the anchor `texel register` holds fixed by default, stays exact: registered with it
  // fixed, the model lands in the truth's frame, where the test views are.
  EXPECT_EQ(scans["texel_synth"]["pose_error_scans"], nlohmann::json::array({1, 2}));
  for (size_t i = 0; i < 3; ++i) {
    const auto& f = truth["frames"][i];
    EXPECT_EQ(f["file_path"], scans["frames"][i]["file_path"]);
    EXPECT_EQ(f["transform_matrix_written"], scans["frames"][i]["transform_matrix"]);
    const Mat4d t = mat(f["transform_matrix_true"]), w = mat(f["transform_matrix_written"]);
    const Eigen::AngleAxisd aa(Mat3d(t.block<3, 3>(0, 0).transpose() * w.block<3, 3>(0, 0)));
    EXPECT_NEAR(aa.angle() * 180 / M_PI, i == 0 ? 0.0 : 2.0, 1e-6) << "scan " << i;
    EXPECT_NEAR((t.block<3, 1>(0, 3) - w.block<3, 1>(0, 3)).norm(), i == 0 ? 0.0 : 0.03, 1e-9) << "scan " << i;
  }
  // An explicit choice: the listed scans only, or every scan.
  auto perturbed = [&](const SynthOptions& opts, const char* name) {
    synthesize(opts, dir / name);
    const auto t = nlohmann::json::parse(read_file(dir / name / "true_poses.json"));
    std::vector<bool> moved;
    for (const auto& f : t["frames"]) moved.push_back(f["transform_matrix_true"] != f["transform_matrix_written"]);
    return moved;
  };
  SynthOptions listed = o;
  listed.pose_error_scans = {0, 2};
  EXPECT_EQ(perturbed(listed, "listed"), (std::vector<bool>{true, false, true}));
  SynthOptions all = o;
  all.pose_error_all = true;
  EXPECT_EQ(perturbed(all, "all"), (std::vector<bool>{true, true, true}));
  // The truth goes along when the dataset is written again (convert, register), as its scans do.
  write_native_dataset(load_dataset(dir / "ds"), dir / "converted");
  const auto carried = nlohmann::json::parse(read_file(dir / "converted" / "true_poses.json"));
  const auto converted = nlohmann::json::parse(read_file(dir / "converted" / "transforms.json"));
  ASSERT_EQ(carried["frames"].size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(carried["frames"][i]["file_path"], converted["frames"][i]["file_path"]);
    EXPECT_EQ(carried["frames"][i]["transform_matrix_true"], truth["frames"][i]["transform_matrix_true"]);
  }
  SynthOptions beyond = o;
  beyond.pose_error_scans = {3};
  EXPECT_THROW(synthesize(beyond, dir / "beyond"), Error);
  EXPECT_FALSE(fs::exists(dir / "beyond"));
}

TEST(SynthCli, WritesADatasetThatInfoLoads) {
  const auto dir = test::temp_dir();
  const auto out = dir / "cli ds";
  const auto r = test::run_cli("synth --out " + test::shell_quote(out.string()) +
                               " --scans 2 --test-views 2 --color-size 64x48 --depth-size 32x24 --depth-type z"
                               " --depth-format png16 --noise 0.001,0.001 --beam 0.6 --dropout 0.05 --seed 5");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto info = test::run_cli("info " + test::shell_quote(out.string()));
  EXPECT_EQ(info.code, 0) << info.err;
  const TexelModel m = load_dataset(out);
  ASSERT_EQ(m.scans.size(), 2u);
  EXPECT_EQ(m.test_views.size(), 2u);
  EXPECT_EQ(m.scans[0].grid.w, 32);
  EXPECT_EQ(m.scans[0].color.w, 64);
  EXPECT_EQ(m.scans[0].source_depth_type, DepthType::Z);
  EXPECT_DOUBLE_EQ(m.scans[0].noise.sigma0, 0.001);
  EXPECT_GT(m.scans[0].valid_count(), 0.8 * 32 * 24);
  EXPECT_LT(m.scans[0].valid_count(), 32u * 24);  // dropout
  const auto top = nlohmann::json::parse(read_file(out / "transforms.json"));
  EXPECT_EQ(top["texel_synth"]["seed"], 5);
  EXPECT_FALSE(fs::exists(dir / (".cli ds.tmp")));

  const auto bad = test::run_cli("synth --out " + test::shell_quote((dir / "x").string()) + " --color-size 64by48");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("--color-size"), std::string::npos) << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  EXPECT_EQ(bad.err.find("synth: synth:"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "x"));
  for (const char* scans : {"1.5", "-1", "all,2", "9"}) {
    const auto e = test::run_cli("synth --out " + test::shell_quote((dir / "x").string()) +
                                 " --scans 2 --test-views 0 --color-size 32x24 --depth-size 16x12 --pose-error 1,0.01"
                                 " --pose-error-scans " + scans);
    EXPECT_EQ(e.code, 1) << scans << ": " << e.err;
    EXPECT_NE(e.err.find("--pose-error-scans"), std::string::npos) << e.err;
    EXPECT_EQ(std::count(e.err.begin(), e.err.end(), '\n'), 1) << e.err;
    EXPECT_FALSE(fs::exists(dir / "x")) << scans;
  }
  {  // a scan that does not exist is refused with no pose error too
    const auto e = test::run_cli("synth --out " + test::shell_quote((dir / "x").string()) +
                                 " --scans 2 --test-views 0 --color-size 32x24 --depth-size 16x12 --pose-error-scans 9");
    EXPECT_EQ(e.code, 1) << e.err;
    EXPECT_NE(e.err.find("--pose-error-scans 9: there are 2 scans"), std::string::npos) << e.err;
    EXPECT_FALSE(fs::exists(dir / "x"));
  }
  const auto missing = test::run_cli("synth --out " + test::shell_quote((dir / "y").string()) + " --scene /nonexistent.gltf");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("/nonexistent.gltf"), std::string::npos) << missing.err;
  // Options that leave no return (a range limit in front of everything) give no dataset: synth
  // reads its output back as every command would before it replaces --out.
  const auto empty = test::run_cli("synth --out " + test::shell_quote((dir / "z").string()) +
                                   " --scans 2 --test-views 1 --color-size 32x24 --depth-size 16x12 --max-range 1e-6");
  EXPECT_EQ(empty.code, 1) << empty.err;
  EXPECT_NE(empty.err.find("cannot use"), std::string::npos) << empty.err;
  EXPECT_NE(empty.err.find("no scan has a valid depth sample"), std::string::npos) << empty.err;
  EXPECT_EQ(empty.err.find(".tmp"), std::string::npos) << empty.err;  // names --out, not its temporary
  EXPECT_FALSE(fs::exists(dir / "z"));

  // A warning about a file being written names it where it will be, not in the staging folder:
  // here a scan turned away from the room, which sees nothing.
  const auto one = test::run_cli("synth --out " + test::shell_quote((dir / "one").string()) +
                                 " --scans 1 --test-views 0 --color-size 32x24 --depth-size 16x12");
  ASSERT_EQ(one.code, 0) << one.err;
  const Mat4d seen = load_dataset(dir / "one").scans[0].world_from_color;
  Mat4d away = seen;
  away.block<3, 1>(0, 0) *= -1;  // half a turn about the camera's own y axis
  away.block<3, 1>(0, 2) *= -1;
  const auto warned = test::run_cli("synth --out " + test::shell_quote((dir / "w").string()) + " --poses " +
                                    test::shell_quote(test::write_pose_file(dir, {seen, away}).string()) +
                                    " --test-views 1 --color-size 32x24 --depth-size 16x12");
  EXPECT_EQ(warned.code, 0) << warned.err;
  EXPECT_NE(warned.err.find((dir / "w" / "depth" / "scan_001.exr").string() + ": no valid depth sample"), std::string::npos)
      << warned.err;
  EXPECT_EQ(warned.err.find(".tmp"), std::string::npos) << warned.err;
}

// Robustness sweep B7: a 16-bit PNG depth unit that cannot hold the scene's depth faithfully is
// an option error (nothing written); a fine one still works.
TEST(SynthCli, Png16DepthUnitMustRepresentTheRanges) {
  const auto dir = test::temp_dir();
  const std::string base = " --scans 1 --test-views 0 --color-size 32x24 --depth-size 16x12 --depth-format png16";
  const std::pair<const char*, const char*> cases[] = {
      {" --depth-unit 100", "--depth-unit 100 m is too coarse for scan_000"},
      {" --depth-unit 0.1", "--depth-unit 0.1 m is too coarse for scan_000"},
      {" --depth-unit 1e-9", "beyond the 16-bit PNG's 65534 units"},
  };
  for (const auto& [unit, message] : cases) {
    const auto r = test::run_cli("synth --out " + test::shell_quote((dir / "x").string()) + base + unit);
    EXPECT_EQ(r.code, 1) << unit << ": " << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << unit << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / "x")) << unit;
  }
  // Noise-free ranges: 0.1 % of the nearest (about 2 m) bounds the rounding error instead.
  const auto fine = test::run_cli("synth --out " + test::shell_quote((dir / "x").string()) + base +
                                  " --depth-unit 0.004 --noise 0,0");
  EXPECT_EQ(fine.code, 0) << fine.err;
  EXPECT_EQ(fine.err.find("warning"), std::string::npos) << fine.err;
  const auto help = test::run_cli("synth --help");
  EXPECT_NE(help.out.find("rounding"), std::string::npos);
}

// The --depth-unit a 16-bit PNG error suggests works as printed: one check over every scan (the
// farthest depth and the nearest return of all six, not of the first scan that fails), the bound
// rounded the safe way (up for >=, down for <=). Before: "use --depth-unit <= 0.0253" refused
// 0.0253 itself, and ">= 0.00109" then failed on scan_003 with ">= 0.00112".
TEST(SynthCli, Png16SuggestedDepthUnitIsAccepted) {
  const auto dir = test::temp_dir();
  const std::string base = " --test-views 0 --color-size 32x24 --depth-size 80x60 --depth-format png16";
  const std::pair<const char*, const char*> cases[] = {
      {" --radius 60", "use --depth-unit >= "},        // far away: the default 1 mm unit is too fine
      {" --depth-unit 0.0253", "use --depth-unit <= "},  // too coarse for the nearest return
  };
  for (const auto& [args, prefix] : cases) {
    const auto r = test::run_cli("synth --out " + test::shell_quote((dir / "x").string()) + base + args);
    ASSERT_EQ(r.code, 1) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    const size_t at = r.err.find(prefix);
    ASSERT_NE(at, std::string::npos) << args << ": " << r.err;
    const std::string rest = r.err.substr(at + std::string(prefix).size());
    const std::string unit = rest.substr(0, rest.find_first_of(" )\n"));
    ASSERT_FALSE(unit.empty()) << r.err;
    EXPECT_GT(std::strtod(unit.c_str(), nullptr), 0) << unit;
    EXPECT_EQ(r.err.find("--depth-unit " + unit + " m"), std::string::npos) << "suggests the value it refused: " << r.err;
    EXPECT_FALSE(fs::exists(dir / "x")) << args;
    // The suggestion as printed, in place of --depth-unit (the radius kept).
    const std::string again = std::string(args).find("--radius") != std::string::npos ? std::string(args) : std::string();
    const auto ok = test::run_cli("synth --out " + test::shell_quote((dir / "x").string()) + base + again +
                                  " --depth-unit " + unit);
    EXPECT_EQ(ok.code, 0) << args << " --depth-unit " << unit << " (suggested by: " << r.err << "): " << ok.err;
    EXPECT_TRUE(fs::exists(dir / "x" / "transforms.json")) << unit;
    fs::remove_all(dir / "x");
  }
}
