// Importers on layouts the bundled samples do not cover: images at another size than the
// fallback intrinsics' 640x480, frames TUM cannot pair, KITTI tracking-style calib lines,
// upper-case 7-Scenes extensions, a Redwood rgbd.match naming an absent file.
#include <gtest/gtest.h>

#include <fstream>

#include <fmt/format.h>

#include "io/importer_fixtures.h"
#include "support/test_support.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"

using namespace texel;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
}

const ImageU8 kSmall(64, 48, 3, 128);

}  // namespace

// TUM's, 7-Scenes' and Open3D's default intrinsics are for 640x480: scaled to the image size.
TEST(ImporterQuirks, FallbackIntrinsicsAreScaledToTheImageSize) {
  const fs::path tmp = test::temp_dir();
  const auto tum = test::make_tum_fixture(tmp / "rgbd_dataset_freiburg1_xyz", {"frame-000200"}, false);
  std::string rgb = slurp(tum.dir / "rgb.txt");
  for (const auto& e : fs::directory_iterator(tum.dir / "rgb")) {
    save_png(fs::path(e.path()).replace_extension(".png"), kSmall);
    fs::remove(e.path());
  }
  replace_all(rgb, ".jpg", ".png");
  std::ofstream(tum.dir / "rgb.txt") << rgb;
  const Intrinsics t = load_dataset(tum.dir).scans[0].color_intrinsics;
  EXPECT_NEAR(t.fx, 51.73, 1e-9);  // 517.3 / 10
  EXPECT_NEAR(t.fy, 51.65, 1e-9);
  EXPECT_NEAR(t.cx, 31.91, 1e-9);  // (318.6 + 0.5) / 10
  EXPECT_NEAR(t.cy, 25.58, 1e-9);

  const fs::path seven = test::sevenscenes_subset(tmp / "7s", {"frame-000200"});
  fs::remove(seven / "camera-intrinsics.txt");
  fs::remove(seven / "frame-000200.color.jpg");
  save_png(seven / "frame-000200.color.PNG", kSmall);  // an upper-case extension is found too
  const test::CmdResult r = test::run_cli("info " + test::shell_quote(seven.string()));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("f 585, c 320 240, scaled from 640x480 to the 64x48 images"), std::string::npos) << r.err;
  const Intrinsics s = load_dataset(seven).scans[0].color_intrinsics;
  EXPECT_NEAR(s.fx, 58.5, 1e-9);
  EXPECT_NEAR(s.cx, 32.05, 1e-9);
  EXPECT_NEAR(s.cy, 24.05, 1e-9);

  const fs::path rw = tmp / "redwood";
  test::copy_sample(test::redwood_dir(), rw);
  fs::remove(rw / "camera_primesense.json");
  for (int i = 0; i < 5; ++i) {
    fs::remove(rw / "color" / fmt::format("{:05d}.jpg", i));
    save_png(rw / "color" / fmt::format("{:05d}.png", i), kSmall);
  }
  std::string match = slurp(rw / "rgbd.match");
  replace_all(match, ".jpg", ".png");
  std::ofstream(rw / "rgbd.match") << match;
  const Intrinsics w = load_dataset(rw).scans[0].color_intrinsics;
  EXPECT_NEAR(w.fx, 52.5, 1e-9);
  EXPECT_NEAR(w.cx, 32.0, 1e-9);  // (319.5 + 0.5) / 10
}

// Colour images TUM cannot pair (no depth, or no pose, within 0.02 s) are counted and named once.
TEST(ImporterQuirks, TumSkippedFramesAreReported) {
  const auto tum = test::make_tum_fixture(test::temp_dir() / "tum", {"frame-000200"});
  const test::CmdResult r = test::run_cli("info " + test::shell_quote(tum.dir.string()));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("2 colour images skipped (1 without a depth image, 1 without a ground-truth pose within 0.02 s): "
                       "1305031102.000000.jpg, 1305031102.000000.jpg"),
            std::string::npos)
      << r.err;
}

// KITTI tracking calib files write 'R_rect' and 'Tr_velo_cam' without a colon.
TEST(ImporterQuirks, KittiTrackingCalibLines) {
  const fs::path dir = test::temp_dir() / "kitti";
  test::copy_sample(test::kitti_dir(), dir);
  const TexelModel object = load_dataset(dir);
  std::string calib = slurp(dir / "calib" / "000000.txt");
  replace_all(calib, "R0_rect:", "R_rect");
  replace_all(calib, "Tr_velo_to_cam:", "Tr_velo_cam");
  std::ofstream(dir / "calib" / "000000.txt") << calib;
  const TexelModel tracking = load_dataset(dir);
  ASSERT_EQ(tracking.scans.size(), 1u);
  EXPECT_EQ(tracking.scans[0].color_from_depth, object.scans[0].color_from_depth);
  EXPECT_EQ(tracking.scans[0].range, object.scans[0].range);
}

TEST(ImporterQuirks, RedwoodMatchLineNamingAnAbsentFile) {
  const fs::path dir = test::temp_dir() / "redwood";
  test::copy_sample(test::redwood_dir(), dir);
  std::string match = slurp(dir / "rgbd.match");
  replace_all(match, "color/00003.jpg", "color/00009.jpg");
  std::ofstream(dir / "rgbd.match") << match;
  const std::string e = test::error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("color/00009.jpg: missing colour image (listed in rgbd.match line 4)"), std::string::npos) << e;
}
