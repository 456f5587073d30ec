// Native dataset round trip: what is written is read back with the same poses and depths.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "support/test_support.h"
#include "texel/io/dataset.h"
#include "texel/io/dataset_info.h"
#include "texel/io/image_io.h"
#include "texel/io/ply_export.h"
#include "texel/core/error.h"

using namespace texel;
namespace fs = std::filesystem;

namespace {
TexelModel two_scan_model() {
  TexelModel m;
  test::PlaneSpec a;
  m.scans.push_back(test::make_plane_scan(a));
  test::PlaneSpec b;
  b.type = DepthType::Range;
  b.distance = 2.5;
  TexelImage s = test::make_plane_scan(b);
  s.name = "second";
  s.world_from_color = Eigen::Affine3d(Eigen::AngleAxisd(0.3, Vec3d(0.2, 1, 0).normalized())).matrix();
  s.world_from_color.block<3, 1>(0, 3) = Vec3d(0.5, -0.25, 1.0 / 3.0);
  m.scans.push_back(std::move(s));
  m.finalize();
  return m;
}
}  // namespace

TEST(NativeDataset, RoundTripPosesAndDepths) {
  const TexelModel m = two_scan_model();
  const fs::path dir = test::temp_dir() / "ds";
  write_native_dataset(m, dir);
  const TexelModel r = load_dataset(dir);
  ASSERT_EQ(r.scans.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_LT((r.scans[i].world_from_color - m.scans[i].world_from_color).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_EQ(r.scans[i].source_depth_type, m.scans[i].source_depth_type);
    ASSERT_EQ(r.scans[i].range.size(), m.scans[i].range.size());
    for (size_t k = 0; k < r.scans[i].range.size(); ++k)
      ASSERT_NEAR(r.scans[i].range[k], m.scans[i].range[k], 1e-5);
    EXPECT_EQ(r.scans[i].color.data, m.scans[i].color.data);
  }
  EXPECT_EQ(r.scans[1].name, "second");
}

TEST(NativeDataset, TransformsTrainAliasAndUnknownKeysKept) {
  const fs::path dir = test::temp_dir() / "ds";
  write_native_dataset(two_scan_model(), dir);
  std::ifstream in(dir / "transforms.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["my_tool_key"] = {1, 2, 3};
  j["frames"][0]["colmap_im_id"] = 7;
  fs::remove(dir / "transforms.json");
  std::ofstream(dir / "transforms_train.json") << j.dump();
  const TexelModel r = load_dataset(dir);
  EXPECT_EQ(r.scans.size(), 2u);
  EXPECT_EQ(r.metadata["my_tool_key"], nlohmann::json({1, 2, 3}));
  EXPECT_EQ(r.scans[0].extra["colmap_im_id"], 7);
}

TEST(NativeDataset, CameraAngleXAndTopLevelIntrinsics) {
  const fs::path dir = test::temp_dir() / "ds";
  write_native_dataset(two_scan_model(), dir);
  std::ifstream in(dir / "transforms.json");
  nlohmann::json j = nlohmann::json::parse(in);
  for (auto& f : j["frames"])
    for (const char* k : {"fl_x", "fl_y", "cx", "cy", "w", "h"}) f.erase(k);
  j["camera_angle_x"] = 2 * std::atan(32.0 / 60.0);
  std::ofstream(dir / "transforms.json") << j.dump();
  const TexelModel r = load_dataset(dir);
  EXPECT_NEAR(r.scans[0].color_intrinsics.fx, 60.0, 1e-9);
  EXPECT_NEAR(r.scans[0].color_intrinsics.cx, 32.0, 1e-9);
}

TEST(NativeDataset, InfoJsonHasScansAndTestViews) {
  const fs::path dir = test::temp_dir() / "ds";
  write_native_dataset(two_scan_model(), dir);
  const auto res = test::run_cli("info --json " + test::shell_quote(dir.string()));
  ASSERT_EQ(res.code, 0) << res.err;
  const auto j = nlohmann::json::parse(res.out);
  ASSERT_EQ(j["scans"].size(), 2u);
  EXPECT_TRUE(j["test_views"].is_array());
  EXPECT_NEAR(j["scans"][0]["range"]["min"].get<double>(), 2.0, 1e-3);  // z = 2: range just above 2
  EXPECT_NEAR(j["scans"][0]["valid_fraction"].get<double>(), 1.0, 1e-12);
}

TEST(NativeDataset, DatasetWithNoValidDepthIsRefused) {
  TexelModel m;
  TexelImage s = test::make_plane_scan({});
  std::fill(s.range.begin(), s.range.end(), 0.0f);
  m.scans.push_back(s);
  const fs::path dir = test::temp_dir() / "ds";
  write_native_dataset(m, dir);
  const auto res = test::run_cli("info " + test::shell_quote(dir.string()));
  EXPECT_EQ(res.code, 1) << res.err;
  EXPECT_NE(res.err.find("ds: no scan has a valid depth sample"), std::string::npos) << res.err;
}

TEST(NativeDataset, UnicodePathAndDuplicatedFrames) {
  TexelModel m = two_scan_model();
  m.scans.push_back(m.scans[0]);  // same frame twice
  const fs::path dir = test::temp_dir() / "daten-ünïcødé ds";
  write_native_dataset(m, dir);
  const TexelModel r = load_dataset(dir);
  EXPECT_EQ(r.scans.size(), 3u);
}

TEST(NativeDataset, ExportPlyWritesTriangles) {
  const fs::path dir = test::temp_dir();
  write_native_dataset(two_scan_model(), dir / "ds");
  const auto res = test::run_cli("export " + test::shell_quote((dir / "ds").string()) + " --ply " +
                                 test::shell_quote((dir / "m.ply").string()));
  ASSERT_EQ(res.code, 0) << res.err;
  std::ifstream f(dir / "m.ply", std::ios::binary);
  std::string header;
  std::getline(f, header);
  EXPECT_EQ(header, "ply");
  std::string all((std::istreambuf_iterator<char>(f)), {});
  EXPECT_NE(all.find("element face " + std::to_string(2 * 2 * 63 * 47)), std::string::npos);
}

// --silhouettes: the boundary vertices move half a cell outward, as the renderer draws them, so
// a plane scan's mesh spans its grid's whole width and height (pixel edges 0 .. w, 0 .. h), not
// its outermost samples' centres (0.5 .. w - 0.5).
TEST(NativeDataset, ExportSilhouettesReachTheGridsEdge) {
  const fs::path dir = test::temp_dir();
  TexelModel m;
  m.scans.push_back(test::make_plane_scan(test::PlaneSpec{}));
  m.finalize();
  const TexelImage& s = m.scans[0];
  const Mat4d sensor_from_world = s.world_from_sensor().inverse();
  for (bool moved : {false, true}) {
    const fs::path out = dir / (moved ? "moved.ply" : "plain.ply");
    export_ply(m, out, {false, moved});
    std::ifstream f(out, std::ios::binary);
    std::string line;
    size_t vertices = 0;
    while (std::getline(f, line) && line != "end_header")
      if (line.rfind("element vertex ", 0) == 0) vertices = std::stoul(line.substr(15));
    ASSERT_EQ(vertices, size_t(s.grid.w) * size_t(s.grid.h));
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e9), hi = -lo;
    for (size_t i = 0; i < vertices; ++i) {
      float xyz_normal[6];
      uint8_t rgb[3];
      f.read(reinterpret_cast<char*>(xyz_normal), sizeof xyz_normal);
      f.read(reinterpret_cast<char*>(rgb), sizeof rgb);
      const Vec3d p = (sensor_from_world * Vec3d(xyz_normal[0], xyz_normal[1], xyz_normal[2]).homogeneous()).head<3>();
      const auto g = s.grid.position(p);
      ASSERT_TRUE(g.has_value());
      lo = lo.cwiseMin(*g);
      hi = hi.cwiseMax(*g);
    }
    ASSERT_TRUE(f.good());
    const double inset = moved ? 0.0 : 0.5;
    EXPECT_NEAR(lo.x(), inset, 1e-3) << moved;
    EXPECT_NEAR(lo.y(), inset, 1e-3) << moved;
    EXPECT_NEAR(hi.x(), s.grid.w - inset, 1e-3) << moved;
    EXPECT_NEAR(hi.y(), s.grid.h - inset, 1e-3) << moved;
  }
}

// --per-scan: one file per scan, named after it (made file-safe; clashing names get the scan's
// index), all staged before any is put in place, so a failure leaves none of them.
TEST(NativeDataset, ExportPerScanIsAllOrNothing) {
  const fs::path dir = test::temp_dir();
  TexelModel m = two_scan_model();
  m.scans[0].name = "rgb/frame 1";
  m.scans.push_back(m.scans[1]);  // a second "second"
  m.finalize();
  const auto files = export_ply(m, dir / "m.ply", {true});
  const std::vector<fs::path> expected = {dir / "m_rgb_frame_1.ply", dir / "m_001.ply", dir / "m_002.ply"};
  EXPECT_EQ(files, expected);
  for (const fs::path& p : expected) EXPECT_TRUE(fs::is_regular_file(p)) << p;

  const TexelModel two = two_scan_model();
  fs::create_directories(dir / "n_second.ply");  // the second scan's file cannot be written
  EXPECT_THROW(export_ply(two, dir / "n.ply", {true}), Error);
  size_t left = 0;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind("n_", 0) == 0 || e.path().filename().string().rfind(".n_", 0) == 0) ++left;
  EXPECT_EQ(left, 1u);  // only the folder that was in the way
}

namespace {
nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}
void write_json(const fs::path& p, const nlohmann::json& j) { std::ofstream(p) << j.dump(); }
}  // namespace

// The focal length comes from the nearest level that gives fl_x or camera_angle_x: a frame's
// camera_angle_x is not overruled by a top-level fl_x (scans, and test views: frame, test top,
// transforms.json).
TEST(NativeDataset, FrameCameraAngleBeatsInheritedFocal) {
  const fs::path dir = test::temp_dir() / "ds";
  write_native_dataset(two_scan_model(), dir);
  nlohmann::json j = read_json(dir / "transforms.json");
  for (auto& f : j["frames"])
    for (const char* k : {"fl_x", "fl_y", "cx", "cy", "w", "h"}) f.erase(k);
  j["fl_x"] = 40.0;
  j["cx"] = 30.0;
  const double angle = 2 * std::atan(32.0 / 20.0);  // fl_x 20 at w 64
  j["frames"][1]["camera_angle_x"] = angle;
  write_json(dir / "transforms.json", j);
  const nlohmann::json pose = j["frames"][0]["transform_matrix"];
  write_json(dir / "transforms_test.json",
             {{"fl_x", 40.0},
              {"frames",
               {{{"file_path", "images/plane.png"}, {"transform_matrix", pose}, {"camera_angle_x", angle}},
                {{"file_path", "images/second.png"}, {"transform_matrix", pose}}}}});
  const TexelModel r = load_dataset(dir);
  EXPECT_DOUBLE_EQ(r.scans[0].color_intrinsics.fx, 40.0);
  EXPECT_DOUBLE_EQ(r.scans[0].color_intrinsics.cx, 30.0);
  EXPECT_NEAR(r.scans[1].color_intrinsics.fx, 20.0, 1e-9);
  EXPECT_NEAR(r.scans[1].color_intrinsics.cx, 32.0, 1e-9);  // not the top level's cx
  ASSERT_EQ(r.test_views.size(), 2u);
  EXPECT_NEAR(r.test_views[0].intrinsics.fx, 20.0, 1e-9);
  EXPECT_DOUBLE_EQ(r.test_views[1].intrinsics.fx, 40.0);  // the test file's top level
  EXPECT_DOUBLE_EQ(r.test_views[1].intrinsics.cx, 32.0);  // not transforms.json's cx: a set

  // With fl_x the centre comes key by key: a frame's own cy with the top level's fl_x and cx.
  j["frames"][1].erase("camera_angle_x");
  j["frames"][1]["cy"] = 20.0;
  write_json(dir / "transforms.json", j);
  const TexelModel m = load_dataset(dir);
  EXPECT_DOUBLE_EQ(m.scans[1].color_intrinsics.fx, 40.0);
  EXPECT_DOUBLE_EQ(m.scans[1].color_intrinsics.fy, 40.0);
  EXPECT_DOUBLE_EQ(m.scans[1].color_intrinsics.cx, 30.0);
  EXPECT_DOUBLE_EQ(m.scans[1].color_intrinsics.cy, 20.0);

  // And so does fl_y: a frame's own fl_y with the top level's fl_x (it was ignored until session
  // 23); a frame's own fl_x without fl_y is square, whatever fl_y the top level gives.
  j["frames"][1]["fl_y"] = 44.0;
  j["fl_y"] = 42.0;
  j["frames"][0]["fl_x"] = 38.0;
  write_json(dir / "transforms.json", j);
  const TexelModel fy = load_dataset(dir);
  EXPECT_DOUBLE_EQ(fy.scans[1].color_intrinsics.fx, 40.0);
  EXPECT_DOUBLE_EQ(fy.scans[1].color_intrinsics.fy, 44.0);
  EXPECT_DOUBLE_EQ(fy.scans[0].color_intrinsics.fx, 38.0);
  EXPECT_DOUBLE_EQ(fy.scans[0].color_intrinsics.fy, 38.0);
  j["frames"][1].erase("fl_y");
  j["frames"][0].erase("fl_x");
  j.erase("fl_y");
  write_json(dir / "transforms.json", j);

  // A test file that gives only a centre still takes transforms.json's focal length.
  write_json(dir / "transforms_test.json",
             {{"cx", 31.0}, {"frames", {{{"file_path", "images/plane.png"}, {"transform_matrix", pose}}}}});
  const TexelModel t = load_dataset(dir);
  ASSERT_EQ(t.test_views.size(), 1u);
  EXPECT_DOUBLE_EQ(t.test_views[0].intrinsics.fx, 40.0);
  EXPECT_DOUBLE_EQ(t.test_views[0].intrinsics.cx, 31.0);
}

// A file_path without extension whose name holds a dot (a TUM timestamp) gets '.png' too, and
// keeps its whole name; when neither exists the error names both.
TEST(NativeDataset, DottedNameWithoutExtensionGetsPng) {
  const fs::path dir = test::temp_dir() / "ds";
  write_native_dataset(two_scan_model(), dir);
  fs::rename(dir / "images" / "plane.png", dir / "images" / "1305031102.175304.png");
  nlohmann::json j = read_json(dir / "transforms.json");
  j["frames"][0]["file_path"] = "images/1305031102.175304";
  write_json(dir / "transforms.json", j);
  const TexelModel r = load_dataset(dir);
  EXPECT_EQ(r.scans[0].name, "1305031102.175304");
  EXPECT_EQ(r.scans[0].color_path.filename(), "1305031102.175304.png");
  fs::remove(dir / "images" / "1305031102.175304.png");
  const std::string e = test::error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("1305031102.175304: file not found (tried 1305031102.175304 and 1305031102.175304.png)"),
            std::string::npos)
      << e;
}

TEST(NativeDataset, FlatTransformMatrixIsNamedAsSuch) {
  const fs::path dir = test::temp_dir() / "ds";
  write_native_dataset(two_scan_model(), dir);
  nlohmann::json j = read_json(dir / "transforms.json");
  j["frames"][0]["transform_matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 2, 0, 0, 0, 1};
  write_json(dir / "transforms.json", j);
  const std::string e = test::error_of([&] { load_dataset(dir); });
  EXPECT_NE(e.find("'transform_matrix' must be 4 rows of 4 numbers, got a flat list of 16 numbers"), std::string::npos)
      << e;
}

// convert: a view's mask and a view named like it never share a file, and transforms_test.json's
// unknown top-level keys are kept as transforms.json's are.
TEST(NativeDataset, ConvertKeepsTestMasksApartAndTestTopLevelKeys) {
  const fs::path tmp = test::temp_dir(), dir = tmp / "ds", out = tmp / "out";
  write_native_dataset(two_scan_model(), dir);
  fs::copy_file(dir / "images" / "second.png", dir / "images" / "plane_mask.png");
  ImageU8 mask(64, 48, 1, 255);
  save_png(dir / "m.png", mask);
  const nlohmann::json pose = read_json(dir / "transforms.json")["frames"][0]["transform_matrix"];
  write_json(dir / "transforms_test.json",
             {{"scene_note", "test top"},
              {"fl_x", 60.0},
              {"frames",
               {{{"file_path", "images/plane.png"}, {"mask_path", "m.png"}, {"transform_matrix", pose}},
                {{"file_path", "images/plane_mask.png"}, {"transform_matrix", pose}}}}});
  write_native_dataset(load_dataset(dir), out);
  const nlohmann::json t = read_json(out / "transforms_test.json");
  EXPECT_EQ(t["scene_note"], "test top");
  EXPECT_FALSE(read_json(out / "transforms.json").contains("texel_test_metadata"));
  ASSERT_EQ(t["frames"].size(), 2u);
  const std::string m0 = t["frames"][0]["mask_path"], f1 = t["frames"][1]["file_path"];
  EXPECT_NE(m0, f1);
  EXPECT_EQ(load_color(out / m0).data, load_color(dir / "m.png").data);
  EXPECT_EQ(load_color(out / f1).data, load_color(dir / "images" / "plane_mask.png").data);
  const TexelModel r = load_dataset(out);
  EXPECT_EQ(r.test_views.size(), 2u);
}

// A dataset whose images lie in an earlier output folder (by ../ paths) is not written over that
// folder: replacing it whole deleted the images the input reads, and the command said nothing
// (register, convert and eval replace folders; the input's own folder is refused before the load).
TEST(NativeDataset, AnOutputFolderHoldingTheInputsFilesIsRefused) {
  const fs::path dir = test::temp_dir();
  write_native_dataset(two_scan_model(), dir / "BB");
  std::ifstream in(dir / "BB" / "transforms.json");
  nlohmann::json j = nlohmann::json::parse(in);
  for (auto& f : j["frames"])
    for (const char* key : {"file_path", "depth_file_path"}) f[key] = "../BB/" + f[key].get<std::string>();
  fs::create_directories(dir / "AA");
  std::ofstream(dir / "AA" / "transforms.json") << j.dump();
  const TexelModel aa = load_dataset(dir / "AA");
  const std::string e = test::error_of([&] { write_native_dataset(aa, dir / "BB"); });
  EXPECT_NE(e.find("BB: holds "), std::string::npos) << e;
  EXPECT_NE(e.find("a file of the dataset it reads"), std::string::npos) << e;
  EXPECT_NO_THROW(load_dataset(dir / "AA"));  // its images are still there
  EXPECT_EQ(test::error_of([&] { check_output_folder_not_input(aa, dir / "CC"); }), "");  // a new folder
  write_native_dataset(aa, dir / "CC");
  EXPECT_EQ(test::error_of([&] { check_output_folder_not_input(aa, dir / "CC"); }), "");  // holds none of them
}
