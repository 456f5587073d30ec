// What the importers refuse, found by a sweep of damaged foreign datasets: each used to load (exit
// 0) into something wrong: a scan twice at two poses, the default camera in place of a broken
// camera file, a skew dropped, a wrapped width, a vertex of inf, or a quadratic association.
#include <gtest/gtest.h>

#include <fstream>

#include <fmt/format.h>

#include "io/importer_fixtures.h"
#include "support/test_support.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"

using namespace texel;
namespace fs = std::filesystem;

namespace {

void replace_once(std::string& s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  s.replace(at, from.size(), to);
}

void expect_error(const fs::path& dir, const std::string& message) {
  const std::string e = test::error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find(message), std::string::npos) << e;
}

}  // namespace

TEST(ImporterRefusals, StanfordVertexBeyondFloatsRepeatedScanAndFarPose) {
  const fs::path tmp = test::temp_dir();
  auto copy = [&](const char* name) {
    const fs::path dir = tmp / name;
    test::copy_sample(test::stanford_dir(), dir);
    return dir;
  };
  const fs::path vertex = copy("vertex");
  std::string ply = read_file(vertex / "bun045.ply");
  const size_t body = ply.find("end_header\n") + 11;
  ply.replace(body, ply.find('\n', body) - body, "1e39 0 0");  // inf as a float
  std::ofstream(vertex / "bun045.ply") << ply;
  expect_error(vertex, "bun045.ply: vertex 0 (1e+39 0 0) lies beyond the 1e+08 m that texel accepts");

  const fs::path twice = copy("twice");
  std::ofstream(twice / "bun.conf", std::ios::app) << "bmesh bun045.ply 0.1 0 0 0 0 0 1\n";
  expect_error(twice, "lists bun045.ply again (first at line 3)");

  const fs::path far = copy("far");
  std::string conf = read_file(far / "bun.conf");
  replace_once(conf, "bmesh bun045.ply -0.0520211", "bmesh bun045.ply 1e300");
  std::ofstream(far / "bun.conf") << conf;
  expect_error(far, "bun.conf:3: translation 1e+300");
}

TEST(ImporterRefusals, TumCrowdedStampsAndOneImageAtTwoStamps) {
  const fs::path tmp = test::temp_dir();
  const auto crowded = test::make_tum_fixture(tmp / "crowded", {"frame-000200"});
  {
    std::ofstream rgb(crowded.dir / "rgb.txt"), depth(crowded.dir / "depth.txt");
    for (int i = 0; i < 100; ++i) {  // all at one stamp: 10,000 candidate pairs
      rgb << fmt::format("0 rgb/a{}.jpg\n", i);
      depth << fmt::format("0 depth/a{}.png\n", i);
    }
  }
  expect_error(crowded.dir, "depth.txt: 100 depth images lie within 0.02 s of colour image a0.jpg (rgb.txt line 1)");

  const auto twice = test::make_tum_fixture(tmp / "twice", {"frame-000200", "frame-000210"});
  // The second frame's stamps (and ground truth) now list the first frame's images.
  std::string rgb = read_file(twice.dir / "rgb.txt"), depth = read_file(twice.dir / "depth.txt");
  replace_once(rgb, "rgb/1305031102.500000.jpg", "rgb/1305031102.000000.jpg");
  replace_once(depth, "depth/1305031102.508000.png", "depth/1305031102.008000.png");
  std::ofstream(twice.dir / "rgb.txt") << rgb;
  std::ofstream(twice.dir / "depth.txt") << depth;
  expect_error(twice.dir, "lists rgb/1305031102.000000.jpg again (first at line 3), a second scan of one image");
}

TEST(ImporterRefusals, RedwoodRepeatedImageSkewAndWrappedWidth) {
  const fs::path tmp = test::temp_dir();
  auto copy = [&](const char* name) {
    const fs::path dir = tmp / name;
    test::copy_sample(test::redwood_dir(), dir);
    return dir;
  };
  const fs::path twice = copy("twice");
  std::string match = read_file(twice / "rgbd.match");
  replace_once(match, "depth/00001.png color/00001.jpg", "depth/00000.png color/00000.jpg");
  std::ofstream(twice / "rgbd.match") << match;
  expect_error(twice, "rgbd.match:2: lists depth/00000.png again (first at line 1)");

  const fs::path skew = copy("skew");
  std::string k = read_file(skew / "camera_primesense.json");
  replace_once(k, "\t\t0,\n\t\t525.0", "\t\t50,\n\t\t525.0");  // column-major: the 4th number is the skew
  std::ofstream(skew / "camera_primesense.json") << k;
  expect_error(skew, "camera_primesense.json: 'intrinsic_matrix' has a skew of 50");

  const fs::path wide = copy("wide");
  k = read_file(wide / "camera_primesense.json");
  replace_once(k, "\"width\" : 640", "\"width\" : 4294967936");  // 640 + 2^32
  std::ofstream(wide / "camera_primesense.json") << k;
  expect_error(wide, "camera_primesense.json: 'width' must be a positive integer (at most 1000000), not 4294967936");

  const fs::path link = copy("link");
  fs::remove(link / "camera_primesense.json");
  fs::create_symlink("/nonexistent/camera.json", link / "camera_primesense.json");
  expect_error(link, "camera_primesense.json: is a broken symbolic link");
}

TEST(ImporterRefusals, SevenScenesSkewBrokenFilesFarPoseAndOddDepthShape) {
  const fs::path tmp = test::temp_dir();
  const std::vector<std::string> ids = {"frame-000200", "frame-000210"};
  const fs::path skew = test::sevenscenes_subset(tmp / "skew", ids);
  std::ofstream(skew / "camera-intrinsics.txt") << "585 50 320\n0 585 240\n0 0 1\n";
  expect_error(skew, "camera-intrinsics.txt: the camera matrix has a skew of 50");
  std::ofstream(skew / "camera-intrinsics.txt") << "585 1e-17 320\n0 585 240\n0 0 1\n";  // rounding, not skew
  EXPECT_NO_THROW(load_dataset(skew));

  const fs::path link = test::sevenscenes_subset(tmp / "link", ids);
  fs::remove(link / "camera-intrinsics.txt");
  fs::create_symlink("/nonexistent/K.txt", link / "camera-intrinsics.txt");
  expect_error(link, "camera-intrinsics.txt: is a broken symbolic link");

  const fs::path folder = test::sevenscenes_subset(tmp / "folder", ids);
  fs::remove(folder / "frame-000210.pose.txt");
  fs::create_directory(folder / "frame-000210.pose.txt");
  expect_error(folder, "frame-000210.pose.txt: is a folder");

  const fs::path far = test::sevenscenes_subset(tmp / "far", ids);
  std::ofstream(far / "frame-000210.pose.txt") << "1 0 0 1e300\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  expect_error(far, "frame-000210.pose.txt: camera-to-world: the pose places the camera at 1e+300 0 0 m");

  const fs::path binary = test::sevenscenes_subset(tmp / "binary", ids);
  std::ofstream(binary / "frame-000210.pose.txt", std::ios::binary) << std::string("\xff\xfe\x00\x01 1 0 0\n", 11);
  expect_error(binary, "'\\xff\\xfe\\x00\\x01' is not a number");

  const fs::path size = test::sevenscenes_subset(tmp / "size", ids);
  save_png(size / "frame-000210.color.png", ImageU8(64, 48, 3, 128));  // .png before .jpg
  expect_error(size, "frame-000210.color.png: colour image is 64x48 but frame-000200.color.jpg is 640x480");

  const fs::path shape = test::sevenscenes_subset(tmp / "shape", ids);
  save_png16(shape / "frame-000210.depth.png", ImageU16(64, 480, 1, 1000));
  const test::CmdResult r = test::run_cli("info " + test::shell_quote(shape.string()));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("frame-000210.depth.png: depth is 64x480 and colour 640x480 (different shapes)"), std::string::npos)
      << r.err;
}
