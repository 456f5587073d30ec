// Legal but unusual datasets: they must load, with the values they hold.
#include <algorithm>
#include <fstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "bad_input_fixture.h"
#include "texel/io/dataset.h"

using namespace texel;
using test::BadInput;
using test::encode_with_opencv;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {
json info_json(const test::CmdResult& r) {
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  return r.code == 0 ? json::parse(r.out) : json::object({{"scans", json::array()}});
}
}  // namespace

TEST_F(BadInput, ScanWithNoValidDepth) {
  write_text("depth/b.pfm", [] {
    std::string s = "Pf\n16 12\n-1.0\n";
    s.append(16 * 12 * sizeof(float), '\0');
    return s;
  }());
  frame(1)["depth_file_path"] = "depth/b.pfm";
  write_json();
  // It loads, with one warning naming its depth file.
  const auto r = info("--json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("b.pfm: no valid depth sample"), std::string::npos) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["scans"].size(), 2u);
  EXPECT_EQ(j["scans"][1]["valid_fraction"], 0.0);
  EXPECT_TRUE(j["scans"][1]["range"].is_null());
  EXPECT_EQ(j["scans"][0]["valid_fraction"], 1.0);
  // A dataset where no scan has a return cannot show anything: refused.
  j_["frames"].erase(0);
  write_json();
  expect_refused(info(), dir_.filename().string(), {"no scan has a valid depth sample"});
  const auto one = info();
  EXPECT_EQ(std::count(one.err.begin(), one.err.end(), '\n'), 1) << one.err;
}

TEST_F(BadInput, SingleScan) {
  j_["frames"].erase(1);
  write_json();
  const json j = info_json(info("--json"));
  ASSERT_EQ(j["scans"].size(), 1u);
  EXPECT_EQ(j["scans"][0]["name"], "a");
}

TEST_F(BadInput, DuplicatedFrames) {
  // The same colour and depth files twice is a copy-paste slip, refused naming both frames.
  j_["frames"].push_back(frame(0));
  write_json();
  auto r = info();
  expect_refused(r, "transforms.json", {"frame 2 repeats frame 0 (images/a.png)"});
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  // The same colour image over another depth file is legal (two range images, one camera).
  frame(2)["depth_file_path"] = frame(1)["depth_file_path"];
  write_json();
  const json j = info_json(info("--json"));
  ASSERT_EQ(j["scans"].size(), 3u);
  EXPECT_EQ(j["scans"][2]["name"], j["scans"][0]["name"]);
  // A path spelled differently ("./images/a.png") is the same file.
  frame(2)["file_path"] = "./images/a.png";
  frame(2)["depth_file_path"] = frame(0)["depth_file_path"];
  write_json();
  expect_refused(info(), "transforms.json", {"frame 2 repeats frame 0"});
}

TEST_F(BadInput, UnicodePaths) {
  const std::string name = "caf\xc3\xa9 \xe6\x97\xa5\xe6\x9c\xac";  // "café 日本", with a space
  fs::rename(dir_ / "images" / "a.png", dir_ / "images" / (name + ".png"));
  fs::rename(dir_ / "depth", dir_ / ("d\xc3\xa9pth"));
  frame(0)["file_path"] = "images/" + name + ".png";
  frame(0)["depth_file_path"] = "d\xc3\xa9pth/a.exr";
  frame(1)["depth_file_path"] = "d\xc3\xa9pth/b.exr";
  write_json();
  const fs::path moved = dir_.parent_path() / "donn\xc3\xa9" "es";
  fs::rename(dir_, moved);
  dir_ = moved;
  const json j = info_json(info("--json"));
  ASSERT_EQ(j["scans"].size(), 2u);
  EXPECT_EQ(j["scans"][0]["name"], name);
}

TEST_F(BadInput, PathsWithoutExtension) {
  frame(0)["file_path"] = "images/a";
  frame(1)["file_path"] = "./images/b";
  write_json();
  const json j = info_json(info("--json"));
  ASSERT_EQ(j["scans"].size(), 2u);
  EXPECT_EQ(fs::path(j["scans"][0]["color_path"].get<std::string>()).filename(), "a.png");
  EXPECT_EQ(j["scans"][0]["name"], "a");
}

TEST_F(BadInput, Depth16BitPngWith65535MeansNoReturn) {
  cv::Mat d(12, 16, CV_16UC1, cv::Scalar(2000));
  d.rowRange(0, 6).setTo(65535);  // the top half: no return
  std::vector<uchar> buf;
  ASSERT_TRUE(cv::imencode(".png", d, buf));
  write_text("depth/a.png", std::string(buf.begin(), buf.end()));
  frame(0)["depth_file_path"] = "depth/a.png";
  frame(0)["depth_unit_scale_factor"] = 0.001;
  write_json();
  const json j = info_json(info("--json"));
  EXPECT_DOUBLE_EQ(j["scans"][0]["valid_fraction"].get<double>(), 0.5);
  EXPECT_NEAR(j["scans"][0]["range"]["max"].get<double>(), 2.0 * std::sqrt(1 + (7.5 / 15) * (7.5 / 15) + (5.5 / 15) * (5.5 / 15)),
              1e-3);
}

TEST_F(BadInput, ExtraUnknownKeysIgnored) {
  j_["nerfstudio_thing"] = {{"a", json::array({1, "x", nullptr})}};
  j_["applied_transform"] = json::array({json::array({1, 0, 0, 0})});
  frame(0)["colmap_im_id"] = "seven";
  frame(0)["depth_intrinsics"]["vendor_note"] = "hello";
  frame(1)["range_noise"]["sigma2"] = 3;
  write_json();
  const json j = info_json(info("--json"));
  EXPECT_EQ(j["scans"].size(), 2u);
}

TEST_F(BadInput, SharedIntrinsicsAtTopLevelAndCameraAngle) {
  for (auto& f : j_["frames"])
    for (const char* key : {"fl_x", "fl_y", "cx", "cy", "w", "h"}) f.erase(key);
  j_["camera_angle_x"] = 2 * std::atan(16.0 / (2 * 15.0));
  write_json();
  const json j = info_json(info("--json"));
  ASSERT_EQ(j["scans"].size(), 2u);
  EXPECT_NEAR(j["scans"][0]["color_focal"][0].get<double>(), 15.0, 1e-9);
}

// A noise model that is half the range or more (metres-based range_noise on a dataset in
// millimetres) loads, with one warning that asks about the units.
TEST_F(BadInput, RangeNoiseAsLargeAsTheRangeIsWarnedAbout) {
  for (auto& f : j_["frames"]) f["range_noise"] = {{"sigma0", 0.002}, {"sigma1", 10.0}};
  write_json();
  const auto r = info("--json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("are the depths and poses in metres"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(and 1 more scans)"), std::string::npos) << r.err;
}
