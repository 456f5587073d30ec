// Native dataset round trip: what is written is read back with the same poses and depths.
#include <gtest/gtest.h>

#include <fstream>

#include "support/test_support.h"
#include "texel/io/dataset.h"
#include "texel/io/dataset_info.h"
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
