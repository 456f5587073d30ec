// Importers: each source's conventions (intrinsics +0.5, OpenCV -> OpenGL axes, units, names),
// the round trip through the native format, the CLI on every format, and refusal of broken input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>

#include "io/importer_fixtures.h"
#include "support/test_support.h"
#include "texel/core/error.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"
#include "texel/io/importers.h"

using namespace texel;
using test::error_of;
namespace fs = std::filesystem;

namespace {

void write_text(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

}  // namespace

TEST(Importers, DetectsEverySampleLayout) {
  EXPECT_EQ(detect_format(test::redwood_dir()), "redwood");
  EXPECT_EQ(detect_format(test::sevenscenes_dir()), "7scenes");
  EXPECT_EQ(detect_format(test::stanford_dir()), "stanford");
  EXPECT_EQ(detect_format(test::kitti_dir()), "kitti");
  const auto tum = test::make_tum_fixture(test::temp_dir() / "tum", {"frame-000200"});
  EXPECT_EQ(detect_format(tum.dir), "tum");
}

TEST(Importers, RedwoodConventions) {
  const TexelModel m = load_dataset(test::redwood_dir());
  ASSERT_EQ(m.scans.size(), 5u);
  EXPECT_EQ(m.source_format, "redwood");
  EXPECT_EQ(m.scans[0].name, "00000");
  EXPECT_EQ(m.scans[4].name, "00004");
  const Intrinsics& k = m.scans[0].color_intrinsics;
  EXPECT_DOUBLE_EQ(k.fx, 525.0);
  EXPECT_DOUBLE_EQ(k.cx, 320.0);  // Open3D's 319.5 with pixel centres moved to u + 0.5
  EXPECT_DOUBLE_EQ(k.cy, 240.0);
  // trajectory.log frame 0, row 0: -0.2739592... 0.0218193... -0.9614937... -0.3105799...;
  // OpenGL axes negate the y and z columns.
  const Mat4d& t = m.scans[0].world_from_color;
  EXPECT_NEAR(t(0, 0), -0.2739592186924325, 1e-9);
  EXPECT_NEAR(t(0, 1), -0.021819345900466677, 1e-9);
  EXPECT_NEAR(t(0, 2), 0.9614937663021573, 1e-9);
  EXPECT_NEAR(t(0, 3), -0.31057997014702826, 1e-12);
  // Depth is millimetres: the median valid range is about 1.96 m (SOURCE.md: z median 1.861 m).
  std::vector<float> r;
  for (float v : m.scans[0].range)
    if (v > 0) r.push_back(v);
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  EXPECT_NEAR(r[r.size() / 2], 1.96, 0.05);
  EXPECT_EQ(m.scans[0].source_depth_type, DepthType::Z);
}

TEST(Importers, RedwoodTrajectoryChoice) {
  LoadOptions lo;
  lo.trajectory = test::redwood_dir() / "odometry.log";
  const TexelModel odo = load_dataset(test::redwood_dir(), lo);
  // odometry.log starts at identity rotation, translation (2, 2, -0.3) (SOURCE.md).
  EXPECT_NEAR(odo.scans[0].world_from_color(0, 3), 2.0, 1e-9);
  EXPECT_NEAR(odo.scans[0].world_from_color(1, 1), -1.0, 1e-9);
  lo.trajectory = "odometry.log";  // relative to the dataset folder
  EXPECT_NEAR(load_dataset(test::redwood_dir(), lo).scans[0].world_from_color(0, 3), 2.0, 1e-9);

  const fs::path dir = test::temp_dir() / "redwood";
  test::copy_sample(test::redwood_dir(), dir);
  fs::rename(dir / "trajectory.log", dir / "gt.log");
  const std::string e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("--trajectory"), std::string::npos) << e;
  lo.trajectory = "missing.log";
  EXPECT_NE(error_of([&] { load_dataset(dir, lo); }).find("missing.log"), std::string::npos);
}

TEST(Importers, RedwoodBrokenInputNamesTheFile) {
  const fs::path dir = test::temp_dir() / "redwood";
  test::copy_sample(test::redwood_dir(), dir);
  const std::string log = slurp(dir / "trajectory.log");
  // Four poses for five frames.
  write_text(dir / "trajectory.log", log.substr(0, log.find("4 4 5")));
  std::string e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("trajectory.log: holds 4 poses but the dataset has 5 frames"), std::string::npos) << e;
  // A scaled (non-rigid) matrix.
  std::string scaled = log;
  scaled.replace(scaled.find("-0.2739592186924325"), 19, "-0.5479184373848650");
  write_text(dir / "trajectory.log", scaled);
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("trajectory.log: frame 0: pose is not a rigid transform"), std::string::npos) << e;
  // A malformed number, with its line.
  std::string bad = log;
  bad.replace(bad.find("0.5730122438481298"), 18, "0.57x");
  write_text(dir / "trajectory.log", bad);
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("trajectory.log:3: matrix row: '0.57x' is not a number"), std::string::npos) << e;
  // Intrinsics for another image size.
  write_text(dir / "trajectory.log", log);
  write_text(dir / "camera_primesense.json", R"({"width": 320, "height": 240, "intrinsic_matrix": [525,0,0,0,525,0,159.5,119.5,1]})");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("camera_primesense.json: intrinsics are for 320x240"), std::string::npos) << e;
  // A missing depth image named in rgbd.match.
  fs::remove(dir / "camera_primesense.json");
  fs::remove(dir / "depth" / "00003.png");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("00003.png: missing depth image"), std::string::npos) << e;
}

TEST(Importers, RedwoodUnusableIntrinsicsJsonIsRefusedNotDefaulted) {
  const fs::path dir = test::temp_dir() / "redwood";
  test::copy_sample(test::redwood_dir(), dir);
  const fs::path k = dir / "camera_primesense.json";
  write_text(k, "");
  std::string e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("camera_primesense.json: empty file"), std::string::npos) << e;
  write_text(k, "[]");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("camera_primesense.json: expected a JSON object with 'intrinsic_matrix'"), std::string::npos) << e;
  EXPECT_NE(e.find("got array"), std::string::npos) << e;
  write_text(k, R"({"width": 640, "height": 480})");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("camera_primesense.json: expected a JSON object with 'intrinsic_matrix'"), std::string::npos) << e;
  write_text(k, "{\"width\": 6");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("camera_primesense.json: truncated JSON"), std::string::npos) << e;
  // An unrelated JSON beside no intrinsics file keeps Open3D's default, as no file does.
  fs::remove(k);
  write_text(dir / "notes.json", "[]");
  const TexelModel m = load_dataset(dir);
  EXPECT_DOUBLE_EQ(m.scans[0].color_intrinsics.fx, 525.0);
}

// Only a JSON whose top level is a PinholeCameraIntrinsic is the camera: an Open3D
// PinholeCameraTrajectory holds 'intrinsic_matrix' nested (parameters[].intrinsic), and sorting
// first it was chosen and refused.
TEST(Importers, RedwoodIntrinsicsJsonIsChosenByItsTopLevel) {
  const fs::path dir = test::temp_dir() / "redwood";
  test::copy_sample(test::redwood_dir(), dir);
  write_text(dir / "a_trajectory.json",
             R"({"class_name":"PinholeCameraTrajectory","parameters":[{"class_name":"PinholeCameraParameters",)"
             R"("extrinsic":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1],)"
             R"("intrinsic":{"height":480,"intrinsic_matrix":[600,0,0,0,600,0,319.5,239.5,1],"width":640}}]})");
  TexelModel m = load_dataset(dir);
  EXPECT_DOUBLE_EQ(m.scans[0].color_intrinsics.fx, 525.0);  // camera_primesense.json's, not the trajectory's 600
  // A second copy of the same camera is no ambiguity.
  fs::copy_file(dir / "camera_primesense.json", dir / "camera_intrinsic.json");
  m = load_dataset(dir);
  EXPECT_DOUBLE_EQ(m.scans[0].color_intrinsics.fx, 525.0);
  // Two that differ: refused, naming both, rather than one picked by name.
  write_text(dir / "camera_intrinsic.json", R"({"width": 640, "height": 480, "intrinsic_matrix": [600,0,0,0,600,0,319.5,239.5,1]})");
  std::string e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("several PinholeCameraIntrinsic JSONs that differ (camera_intrinsic.json, camera_primesense.json)"),
            std::string::npos)
      << e;
  // None at the top level: the trajectory is refused as before, not read as the camera nor defaulted.
  fs::remove(dir / "camera_intrinsic.json");
  fs::remove(dir / "camera_primesense.json");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("a_trajectory.json: expected a JSON object with 'intrinsic_matrix'"), std::string::npos) << e;
}

TEST(Importers, SevenScenesConventions) {
  const fs::path dir = test::sevenscenes_subset(test::temp_dir() / "7s", {"frame-000200", "frame-000390"});
  const TexelModel m = load_dataset(dir);
  ASSERT_EQ(m.scans.size(), 2u);
  EXPECT_EQ(m.scans[0].name, "frame-000200");
  EXPECT_EQ(m.scans[1].name, "frame-000390");
  EXPECT_DOUBLE_EQ(m.scans[0].color_intrinsics.fx, 585.0);
  EXPECT_DOUBLE_EQ(m.scans[0].color_intrinsics.cx, 320.5);
  EXPECT_DOUBLE_EQ(m.scans[0].grid.pinhole.cy, 240.5);
  // pose.txt row 0 is 0.97225642 0.16427894 -0.16609631 -0.70353621; y, z columns negated.
  // KinectFusion's rotations are not quite orthonormal (singular values 0.99992): the importer
  // takes the nearest rotation, which moves entries by up to 1e-4, and keeps the translation.
  const Mat4d& t = m.scans[0].world_from_color;
  EXPECT_NEAR(t(0, 0), 0.97225642, 1e-4);
  EXPECT_NEAR(t(0, 1), -0.16427894, 1e-4);
  EXPECT_NEAR(t(0, 2), 0.16609631, 1e-4);
  EXPECT_NEAR(t(0, 3), -0.70353621, 1e-12);
  EXPECT_TRUE(is_rigid(t, 1e-12));
  // Depth in millimetres: SOURCE.md says valid z runs 801..3143 mm over the 20 frames.
  float lo = 1e9f, hi = 0;
  for (const auto& s : m.scans)
    for (int v = 0; v < s.grid.h; ++v)
      for (int u = 0; u < s.grid.w; ++u)
        if (s.valid(u, v)) {
          const double z = range_to_z(s.grid.pinhole, u, v, s.range[s.index(u, v)]);
          lo = std::min(lo, static_cast<float>(z));
          hi = std::max(hi, static_cast<float>(z));
        }
  EXPECT_GE(lo, 0.801f - 1e-4f);
  EXPECT_LE(hi, 3.143f + 1e-4f);
  EXPECT_GT(hi, 2.5f);
}

TEST(Importers, SevenScenesBrokenInputNamesTheFile) {
  const fs::path dir = test::sevenscenes_subset(test::temp_dir() / "7s", {"frame-000200", "frame-000210"});
  write_text(dir / "frame-000210.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 nan\n0 0 0 1\n");
  std::string e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("frame-000210.pose.txt:3: 4x4 matrix: 'nan'"), std::string::npos) << e;
  write_text(dir / "frame-000210.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("frame-000210.pose.txt: expected a 4x4 matrix (16 numbers), found 12"), std::string::npos) << e;
  write_text(dir / "frame-000210.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 -1 0\n0 0 0 1\n");  // a reflection
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("frame-000210.pose.txt: camera-to-world: pose is not a rigid transform"), std::string::npos) << e;
  fs::copy_file(test::sevenscenes_dir() / "frame-000210.pose.txt", dir / "frame-000210.pose.txt",
                fs::copy_options::overwrite_existing);
  fs::remove(dir / "frame-000210.depth.png");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("frame-000210.depth.png: missing depth image"), std::string::npos) << e;
  fs::copy_file(test::sevenscenes_dir() / "frame-000210.color.jpg", dir / "frame-000210.depth.png");  // 8-bit JPEG
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("frame-000210.depth.png: depth cannot be JPEG"), std::string::npos) << e;
  fs::remove(dir / "frame-000210.depth.png");
  fs::copy_file(test::sevenscenes_dir() / "frame-000210.depth.png", dir / "frame-000210.depth.png");
  write_text(dir / "camera-intrinsics.txt", "585 0 320\n0 -585 240\n0 0 1\n");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("camera-intrinsics.txt: focal lengths must be > 0"), std::string::npos) << e;
}

TEST(Importers, SevenScenesImplausibleIntrinsicsAndOddFrameSizeAreRefused) {
  const fs::path dir = test::sevenscenes_subset(test::temp_dir() / "7s", {"frame-000200", "frame-000210"});
  write_text(dir / "camera-intrinsics.txt", "585 0 1e30\n0 585 240\n0 0 1\n");
  std::string e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("camera-intrinsics.txt: principal point cx"), std::string::npos) << e;
  EXPECT_NE(e.find("640x480"), std::string::npos) << e;
  write_text(dir / "camera-intrinsics.txt", "1e9 0 320\n0 585 240\n0 0 1\n");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("camera-intrinsics.txt: focal length fl_x"), std::string::npos) << e;
  // A colour frame of another size than the first cannot take the same camera matrix.
  fs::copy_file(test::sevenscenes_dir() / "camera-intrinsics.txt", dir / "camera-intrinsics.txt",
                fs::copy_options::overwrite_existing);
  fs::remove(dir / "frame-000210.color.jpg");
  save_png(dir / "frame-000210.color.png", ImageU8(20, 10, 3, 128));
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("frame-000210.color.png: colour image is 20x10 but frame-000200.color.jpg is 640x480"),
            std::string::npos)
      << e;
}

TEST(Importers, SevenScenesColourFramesWithoutAPoseAreReported) {
  const fs::path dir = test::sevenscenes_subset(test::temp_dir() / "7s", {"frame-000200", "frame-000210"});
  fs::remove(dir / "frame-000210.pose.txt");
  const test::CmdResult r = test::run_cli("info " + test::shell_quote(dir.string()));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("1 colour frame without a .pose.txt is skipped (frame-000210.color.jpg)"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.out.find("1 scan,"), std::string::npos) << r.out;
}

TEST(Importers, TumReproducesTheSevenScenesFrames) {
  const std::vector<std::string> ids = {"frame-000200", "frame-000300", "frame-000390"};
  const auto fx = test::make_tum_fixture(test::temp_dir() / "tum", ids);
  const TexelModel tum = load_dataset(fx.dir);
  const TexelModel seven = load_dataset(fx.dir.parent_path() / "tum-7scenes");
  EXPECT_EQ(tum.source_format, "tum");
  // The colour image without a depth within 0.02 s and the pair without ground truth are dropped.
  ASSERT_EQ(tum.scans.size(), ids.size());
  EXPECT_EQ(tum.scans[0].name, "1305031102.000000");
  for (size_t i = 0; i < ids.size(); ++i) {
    const TexelImage &a = tum.scans[i], &b = seven.scans[i];
    EXPECT_LT((a.world_from_color - b.world_from_color).cwiseAbs().maxCoeff(), 1e-9) << ids[i];
    EXPECT_DOUBLE_EQ(a.color_intrinsics.cx, b.color_intrinsics.cx);
    ASSERT_EQ(a.range.size(), b.range.size());
    double worst = 0;
    for (size_t k = 0; k < a.range.size(); ++k) worst = std::max(worst, std::abs(double(a.range[k]) - b.range[k]));
    EXPECT_LT(worst, 1e-5) << ids[i];
    EXPECT_EQ(a.color.data, b.color.data);
  }
}

TEST(Importers, TumDefaultIntrinsicsAndBrokenInput) {
  const auto fx = test::make_tum_fixture(test::temp_dir() / "rgbd_dataset_freiburg1_xyz", {"frame-000200"}, false);
  const TexelModel m = load_dataset(fx.dir);
  EXPECT_DOUBLE_EQ(m.scans[0].color_intrinsics.fx, 517.3);  // TUM's published freiburg1 values
  EXPECT_DOUBLE_EQ(m.scans[0].color_intrinsics.cx, 319.1);
  const std::string gt = slurp(fx.dir / "groundtruth.txt");
  std::string bad = gt;
  bad.replace(bad.rfind('\n', bad.size() - 2) + 1, std::string::npos, "1305031102.004000 0 0 0 0 0 0 2\n");
  write_text(fx.dir / "groundtruth.txt", bad);
  std::string e = error_of([&] { load_dataset(fx.dir); });
  EXPECT_NE(e.find("groundtruth.txt:5: quaternion has norm 2.000000"), std::string::npos) << e;
  write_text(fx.dir / "groundtruth.txt", "1305031102.004000 0 0 0 0 0 1\n");
  e = error_of([&] { load_dataset(fx.dir); });
  EXPECT_NE(e.find("groundtruth.txt:1: 'timestamp tx ty tz qx qy qz qw': expected 8 numbers, found 7"), std::string::npos) << e;
  write_text(fx.dir / "groundtruth.txt", "1305031199 0 0 0 0 0 0 1\n");
  e = error_of([&] { load_dataset(fx.dir); });
  EXPECT_NE(e.find("no frames"), std::string::npos) << e;
  EXPECT_NE(e.find("without a ground-truth pose in groundtruth.txt"), std::string::npos) << e;
  write_text(fx.dir / "groundtruth.txt", "# timestamp tx ty tz qx qy qz qw\n");
  e = error_of([&] { load_dataset(fx.dir); });
  EXPECT_NE(e.find("groundtruth.txt: no poses"), std::string::npos) << e;
  write_text(fx.dir / "groundtruth.txt", "1305031199 0 0 0 0 0 0 1\n");
  write_text(fx.dir / "camera.txt", "517.3 516.5 318.6\n");
  e = error_of([&] { load_dataset(fx.dir); });
  EXPECT_NE(e.find("camera.txt: expected 'fx fy cx cy'"), std::string::npos) << e;
  // A repeated rgb.txt line.
  fs::remove(fx.dir / "camera.txt");
  write_text(fx.dir / "groundtruth.txt", gt);
  const std::string rgb = slurp(fx.dir / "rgb.txt");
  const size_t first = rgb.find("\n1305031102");  // after the two comment lines
  ASSERT_NE(first, std::string::npos) << rgb;
  const std::string line = rgb.substr(first + 1, rgb.find('\n', first + 1) - first);
  write_text(fx.dir / "rgb.txt", rgb + line);
  e = error_of([&] { load_dataset(fx.dir); });
  EXPECT_NE(e.find("rgb.txt:6: repeats line 3 (1305031102.000000 rgb/1305031102.000000.jpg)"), std::string::npos) << e;
}

TEST(Importers, StanfordRangeGridsAsXyzScans) {
  const TexelModel m = load_dataset(test::stanford_dir());
  ASSERT_EQ(m.scans.size(), 3u);  // bun.conf lists ten; only three are bundled
  const TexelImage& s = m.scans[0];
  EXPECT_EQ(s.name, "bun000");
  EXPECT_EQ(s.grid.model, DepthModel::Xyz);
  EXPECT_EQ(s.grid.w, 512);
  EXPECT_EQ(s.grid.h, 400);
  EXPECT_EQ(s.valid_count(), 40256u);  // one grid cell per vertex (SOURCE.md)
  EXPECT_EQ(m.scans[1].valid_count(), 40097u);
  // bun000 has the identity pose: world points are the PLY's, within float precision; the image is
  // upright (PLY row 0 is the bottom), so image row 0 holds the largest y.
  double top_y = -1e9, bottom_y = 1e9;
  for (int u = 0; u < s.grid.w; ++u)
    for (int v = 0; v < s.grid.h; ++v)
      if (s.valid(u, v)) {
        top_y = std::max(top_y, s.point_world(u, v).y());
        break;
      }
  for (int u = 0; u < s.grid.w; ++u)
    for (int v = s.grid.h - 1; v >= 0; --v)
      if (s.valid(u, v)) {
        bottom_y = std::min(bottom_y, s.point_world(u, v).y());
        break;
      }
  EXPECT_NEAR(top_y, 0.18794, 1e-5);     // max y of bun000.ply
  EXPECT_NEAR(bottom_y, 0.0357363, 1e-5);  // min y
  // Sensor in front of every point (looking along -z), and every point's texture coordinate inside
  // the 2x2 grey image.
  for (const TexelImage& sc : m.scans) {
    EXPECT_EQ(sc.color.w, 2);
    EXPECT_EQ(sc.color.data[0], 180);
    for (int v = 0; v < sc.grid.h; ++v)
      for (int u = 0; u < sc.grid.w; ++u)
        if (sc.valid(u, v)) {
          const Vec3d p = sc.point_sensor(u, v);
          ASSERT_LT(p.z(), -0.5);
          const auto px = sc.color_pixel(p);
          ASSERT_TRUE(px);
          ASSERT_TRUE(px->x() > 0 && px->x() < 2 && px->y() > 0 && px->y() < 2) << px->transpose();
        }
  }
  // --view scan:K of a range-only scan renders at the grid's height with the stand-in camera's
  // field of view (it was 2x2 pixels): the same point lands on the same spot of the image.
  const CameraView v = m.scan_view(0);
  EXPECT_EQ(v.intrinsics.h, 400);
  EXPECT_EQ(v.intrinsics.w, 400);
  EXPECT_NEAR(v.intrinsics.fy / v.intrinsics.h, s.color_intrinsics.fy / s.color_intrinsics.h, 1e-12);
  EXPECT_NEAR(v.intrinsics.cx / v.intrinsics.w, s.color_intrinsics.cx / s.color_intrinsics.w, 1e-12);
}

TEST(Importers, StanfordBrokenInputNamesTheFile) {
  const fs::path dir = test::temp_dir() / "bunny";
  fs::create_directories(dir);
  fs::copy_file(test::stanford_dir() / "bun.conf", dir / "bun.conf");
  std::string e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("none of the 10 listed scans is present"), std::string::npos) << e;
  const std::string ply = slurp(test::stanford_dir() / "bun090.ply");
  write_text(dir / "bun090.ply", ply.substr(0, ply.size() / 2));
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("bun090.ply: truncated"), std::string::npos) << e;
  std::string big = ply;
  big.replace(big.find("element range_grid 204800"), 25, "element range_grid 204801");
  write_text(dir / "bun090.ply", big);
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("bun090.ply: range_grid has 204801 cells but num_cols x num_rows is 512x400"), std::string::npos) << e;
  write_text(dir / "bun.conf", "bmesh bun090.ply 0 0 0 0 0 0.5 0.5\n");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("bun.conf:1: quaternion has norm 0.707107"), std::string::npos) << e;
  // A .conf that is not a Stanford one is named rather than "no dataset found" (session 15).
  write_text(dir / "bun.conf", "");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("bun.conf: "), std::string::npos) << e;
  EXPECT_EQ(e.find("no dataset found"), std::string::npos) << e;
  write_text(dir / "bun.conf", "garbage here\n");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("bun.conf:1: unknown keyword 'garbage'"), std::string::npos) << e;
  fs::remove(dir / "bun.conf");
  fs::create_directory(dir / "bun.conf");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("bun.conf: not a readable Stanford .conf"), std::string::npos) << e;
}

// Detection reads the .conf as read_conf does: `mesh` entries (not only `bmesh`), and any
// whitespace after the keyword, are a Stanford layout, not "no dataset found".
TEST(Importers, StanfordConfWithMeshOrTabIsDetected) {
  const fs::path dir = test::temp_dir() / "bunny";
  fs::create_directories(dir);
  fs::copy_file(test::stanford_dir() / "bun000.ply", dir / "bun000.ply");
  const std::string entries = "camera -0.0172 -0.0936 -0.734  -0.0461723 0.970603 -0.235889 0.0124573\n"
                              "KW bun000.ply 0 0 0 0 0 0 1\n";
  for (const char* kw : {"mesh ", "bmesh\t", "mesh\t", "\tbmesh  "}) {
    std::string conf = entries;
    conf.replace(conf.find("KW "), 3, kw);
    write_text(dir / "bun.conf", conf);
    EXPECT_EQ(detect_format(dir), "stanford") << kw;
  }
  const TexelModel m = load_dataset(dir);  // the last: "\tbmesh  bun000.ply ..."
  ASSERT_EQ(m.scans.size(), 1u);
  EXPECT_EQ(m.scans[0].valid_count(), 40256u);
  // A scan keyword only in a comment is no entry: the .conf is named, as any non-Stanford one.
  write_text(dir / "bun.conf", "# bmesh bun000.ply 0 0 0 0 0 0 1\n");
  const std::string e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("bun.conf: "), std::string::npos) << e;
  EXPECT_EQ(e.find("no dataset found"), std::string::npos) << e;
}

// A transforms.json that is a link loop or a dangling link is named as such, not "no dataset found".
TEST(Importers, BrokenTransformsJsonLinkIsNamed) {
  const fs::path dir = test::temp_dir() / "ds";
  fs::create_directories(dir);
  fs::create_symlink("transforms.json", dir / "transforms.json");
  std::string e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("transforms.json: is a broken symbolic link"), std::string::npos) << e;
  fs::remove(dir / "transforms.json");
  fs::create_symlink("gone.json", dir / "transforms.json");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("transforms.json: is a broken symbolic link"), std::string::npos) << e;
}

TEST(Importers, KittiSphericalGridAndCameraProjection) {
  const TexelModel m = load_dataset(test::kitti_dir());
  ASSERT_EQ(m.scans.size(), 1u);
  const TexelImage& s = m.scans[0];
  EXPECT_EQ(s.name, "000000");
  EXPECT_EQ(s.grid.model, DepthModel::Spherical);
  EXPECT_EQ(s.grid.h, 64);
  EXPECT_NEAR((s.grid.sphere.az_max - s.grid.sphere.az_min) / s.grid.w, 0.17 * M_PI / 180, 1e-12);
  EXPECT_TRUE(s.world_from_color.isIdentity(0));
  EXPECT_DOUBLE_EQ(s.color_intrinsics.cx, 604.0814 + 0.5);
  EXPECT_DOUBLE_EQ(s.color_intrinsics.fy, 707.0493);
  // Most valid grid samples land inside the colour image.
  size_t valid = 0, inside = 0;
  for (int v = 0; v < s.grid.h; ++v)
    for (int u = 0; u < s.grid.w; ++u)
      if (s.valid(u, v)) {
        ++valid;
        const auto px = s.color_pixel(s.point_sensor(u, v));
        if (px && px->x() >= 0 && px->x() < s.color.w && px->y() >= 0 && px->y() < s.color.h) ++inside;
      }
  EXPECT_GT(valid, 20000u);
  EXPECT_GT(double(inside) / valid, 0.6) << inside << " of " << valid;

  // texel's colour pixel of a lidar point agrees with KITTI's formula P2 R0_rect Tr_velo_to_cam x
  // (texel's pixel centres sit at +0.5). Calibration values of calib/000000.txt.
  Eigen::Matrix<double, 3, 4> p2, tr;
  p2 << 707.0493, 0, 604.0814, 45.75831, 0, 707.0493, 180.5066, -0.3454157, 0, 0, 1, 0.004981016;
  Mat3d r0;
  r0 << 0.9999128, 0.01009263, -0.008511932, -0.01012729, 0.9999406, -0.004037671, 0.008470675, 0.004123522, 0.9999556;
  tr << 0.006927964, -0.9999722, -0.002757829, -0.02457729, -0.001162982, 0.002749836, -0.9999955, -0.06127237,
      0.9999753, 0.006931141, -0.001143899, -0.3321029;
  Mat4d r0h = Mat4d::Identity(), trh = Mat4d::Identity();
  r0h.block<3, 3>(0, 0) = r0;
  trh.block<3, 4>(0, 0) = tr;
  const std::string bin = slurp(test::kitti_dir() / "velodyne" / "000000.bin");
  double worst = 0;
  size_t checked = 0;
  for (size_t i = 0; i < bin.size() / 16; i += 37) {
    float x[3];
    std::memcpy(x, bin.data() + 16 * i, sizeof x);
    const Vec4d pl(x[0], x[1], x[2], 1);
    const Vec3d h = p2 * r0h * trh * pl;
    if (h.z() < 1) continue;
    const Vec2d kitti(h.x() / h.z(), h.y() / h.z());
    const Vec3d p_sensor(-pl.y(), pl.z(), -pl.x());  // lidar (x fwd, y left, z up) -> sensor axes
    const auto px = s.color_pixel(p_sensor);
    ASSERT_TRUE(px);
    worst = std::max(worst, (*px - Vec2d(0.5, 0.5) - kitti).norm());
    ++checked;
  }
  EXPECT_GT(checked, 500u);
  EXPECT_LT(worst, 0.01) << "px";  // the importer only re-orthonormalises the 7-digit rotations
}

TEST(Importers, KittiBrokenInputNamesTheFile) {
  const fs::path dir = test::temp_dir() / "kitti";
  test::copy_sample(test::kitti_dir(), dir);
  const std::string bin = slurp(dir / "velodyne" / "000000.bin");
  write_text(dir / "velodyne" / "000000.bin", bin.substr(0, bin.size() - 5));
  std::string e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("000000.bin: size 1846139 bytes is not a multiple of 16"), std::string::npos) << e;
  write_text(dir / "velodyne" / "000000.bin", bin);
  const std::string calib = slurp(dir / "calib" / "000000.txt");
  std::string no_p2 = calib;
  no_p2.replace(no_p2.find("P2:"), 3, "PX:");
  write_text(dir / "calib" / "000000.txt", no_p2);
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("000000.txt: missing 'P2:'"), std::string::npos) << e;
  std::string short_r0 = calib;
  short_r0.replace(short_r0.find(" 9.999556000000e-01"), 19, "");
  write_text(dir / "calib" / "000000.txt", short_r0);
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("'R0_rect' must hold 9 numbers, found 8"), std::string::npos) << e;
  write_text(dir / "calib" / "000000.txt", calib);
  fs::remove(dir / "image_2" / "000000.png");
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("000000.png: missing colour image"), std::string::npos) << e;
}

// Every format survives write_native_dataset + load_dataset, and the CLI reads each directly.
class EveryFormat : public ::testing::TestWithParam<std::string> {
 protected:
  fs::path sample() {
    const std::string f = GetParam();
    if (f == "redwood") return test::redwood_dir();
    if (f == "stanford") return test::stanford_dir();
    if (f == "kitti") return test::kitti_dir();
    if (f == "7scenes") return test::sevenscenes_subset(test::temp_dir() / "7s", {"frame-000200", "frame-000250"});
    return test::make_tum_fixture(test::temp_dir() / "tum", {"frame-000200", "frame-000250"}).dir;
  }
};

TEST_P(EveryFormat, ConvertedDatasetRereadsTheSame) {
  const fs::path in = sample();
  const TexelModel m = load_dataset(in);
  EXPECT_EQ(m.source_format, GetParam());
  const fs::path out = test::temp_dir("out") / "native";
  write_native_dataset(m, out);
  const TexelModel r = load_dataset(out);
  EXPECT_EQ(r.source_format, "native");
  ASSERT_EQ(r.scans.size(), m.scans.size());
  for (size_t i = 0; i < m.scans.size(); ++i) {
    const TexelImage &a = m.scans[i], &b = r.scans[i];
    EXPECT_EQ(b.name, a.name);
    EXPECT_EQ(b.grid.model, a.grid.model);
    EXPECT_EQ(b.source_depth_type, a.source_depth_type);
    EXPECT_LT((b.world_from_color - a.world_from_color).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((b.color_from_depth - a.color_from_depth).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((b.world_from_sensor() - a.world_from_sensor()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_NEAR(b.color_intrinsics.cx, a.color_intrinsics.cx, 1e-12);
    EXPECT_NEAR(b.noise.sigma0, a.noise.sigma0, 1e-15);
    EXPECT_NEAR(b.theta / a.theta, 1.0, 1e-4) << a.name;  // the angular pitch (xyz grids: measured)
    ASSERT_EQ(b.range.size(), a.range.size());
    double worst = 0, worst_p = 0;
    for (int v = 0; v < a.grid.h; ++v)
      for (int u = 0; u < a.grid.w; ++u) {
        const size_t k = a.index(u, v);
        worst = std::max(worst, std::abs(double(a.range[k]) - b.range[k]));
        if (a.valid(u, v)) worst_p = std::max(worst_p, (a.point_sensor(u, v) - b.point_sensor(u, v)).norm());
      }
    EXPECT_LT(worst, 1e-5) << a.name;
    EXPECT_LT(worst_p, 1e-5) << a.name;
    EXPECT_EQ(b.color.data, a.color.data);
  }
}

TEST_P(EveryFormat, CliInfoConvertExport) {
  const fs::path in = sample();
  const std::string q = test::shell_quote(in.string());
  auto res = test::run_cli("info --json " + q);
  ASSERT_EQ(res.code, 0) << res.err;
  const auto j = nlohmann::json::parse(res.out);
  const size_t n = j["scans"].size();
  EXPECT_GE(n, 1u);
  const fs::path work = test::temp_dir("out");
  const fs::path out = work / "converted";
  res = test::run_cli("convert " + q + " " + test::shell_quote(out.string()));
  ASSERT_EQ(res.code, 0) << res.err;
  res = test::run_cli("info --json " + test::shell_quote(out.string()));
  ASSERT_EQ(res.code, 0) << res.err;
  EXPECT_EQ(nlohmann::json::parse(res.out)["scans"].size(), n);
  // Frame ids are kept in the written file names.
  EXPECT_TRUE(fs::exists(out / "images" / (j["scans"][0]["name"].get<std::string>() + ".png")));
  const fs::path ply = work / "m.ply";
  res = test::run_cli("export " + q + " --ply " + test::shell_quote(ply.string()));
  ASSERT_EQ(res.code, 0) << res.err;
  const std::string head = slurp(ply).substr(0, 400);
  EXPECT_EQ(head.rfind("ply", 0), 0u);
  EXPECT_EQ(head.find("element face 0"), std::string::npos) << head;
}

INSTANTIATE_TEST_SUITE_P(Importers, EveryFormat, ::testing::Values("redwood", "7scenes", "tum", "stanford", "kitti"));

// The metadata line's frame id says which frame a pose belongs to (robustness sweep B8).
TEST(Importers, RedwoodTrajectoryFrameIds) {
  const fs::path dir = test::temp_dir() / "redwood";
  test::copy_sample(test::redwood_dir(), dir);
  const std::string log = slurp(dir / "trajectory.log");
  std::vector<std::string> lines;
  for (size_t a = 0, b; a < log.size(); a = b + 1) {
    b = log.find('\n', a);
    if (b == std::string::npos) b = log.size();
    lines.push_back(log.substr(a, b - a));
  }
  ASSERT_EQ(lines.size(), 25u);
  auto with = [&](std::vector<std::string> l) {
    std::string s;
    for (const auto& x : l) s += x + "\n";
    return s;
  };
  // A repeated id (line 6 claims frame 0 again), and one beyond the 5 frames.
  auto dup = lines;
  dup[5] = "0 0 1";
  write_text(dir / "trajectory.log", with(dup));
  std::string e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("trajectory.log:6: frame 1: metadata frame id 0 repeats (line 1 has it too)"), std::string::npos) << e;
  auto far = lines;
  far[5] = "99 99 100";
  write_text(dir / "trajectory.log", with(far));
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("trajectory.log:6: frame 1: metadata frame id 99 is out of range: the dataset has 5 frames (ids 0..4)"),
            std::string::npos)
      << e;
  auto frac = lines;
  frac[5] = "1.5 1 2";
  write_text(dir / "trajectory.log", with(frac));
  e = error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("trajectory.log:6: frame 1: metadata line must hold 3 integers"), std::string::npos) << e;
  // Entries out of order are placed by their ids: the same poses as the file in order.
  write_text(dir / "trajectory.log", log);
  const TexelModel in_order = load_dataset(dir);
  auto swapped = lines;
  std::swap_ranges(swapped.begin(), swapped.begin() + 5, swapped.begin() + 5);
  write_text(dir / "trajectory.log", with(swapped));
  const TexelModel out_of_order = load_dataset(dir);
  ASSERT_EQ(out_of_order.scans.size(), 5u);
  for (size_t i = 0; i < 5; ++i)
    EXPECT_TRUE(out_of_order.scans[i].world_from_color.isApprox(in_order.scans[i].world_from_color, 1e-12)) << i;
}
