// Broken transforms.json / transforms_test.json: each refused with a short message naming the
// file and the problem, through `texel info`.
#include <algorithm>
#include <fstream>
#include <limits>

#include <opencv2/core.hpp>

#include "bad_input_fixture.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"
#include "texel/io/json_parse.h"

using namespace texel;
using test::BadInput;
using test::expect_refused;
using nlohmann::json;
namespace fs = std::filesystem;

TEST_F(BadInput, ValidDatasetLoads) {  // the baseline every other case breaks
  const auto r = info();
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
}

TEST_F(BadInput, MalformedJson) {
  write_text("transforms.json", "{\"frames\": [ {\"file_path\": \"images/a.png\",, } ] }");
  expect_refused(info(), "transforms.json", {"malformed"});
}

TEST_F(BadInput, TruncatedJson) {
  const std::string text = j_.dump(2);
  write_text("transforms.json", text.substr(0, text.size() / 2));
  expect_refused(info(), "transforms.json", {"truncated"});
}

TEST_F(BadInput, EmptyJsonFile) {
  write_text("transforms.json", "");
  expect_refused(info(), "transforms.json", {"empty", "truncated"});
}

TEST_F(BadInput, TopLevelNotAnObject) {
  write_text("transforms.json", "[1, 2, 3]");
  expect_refused(info(), "transforms.json", {"object"});
}

TEST_F(BadInput, DeeplyNestedJsonNeitherCrashesNorHangs) {
  write_text("transforms.json", "{\"frames\": " + std::string(200000, '[') + std::string(200000, ']') + "}");
  expect_refused(info(), "transforms.json", {"frame"});
}

// Sweep 26: nlohmann keeps a repeated key's last value, so which fl_x counted was silent.
TEST_F(BadInput, RepeatedKeyIsRefused) {
  std::string text = j_.dump(2);
  text.replace(text.find("\"fl_x\": "), 0, "\"fl_x\": 50, ");
  write_text("transforms.json", text);
  expect_refused(info(), "transforms.json", {"fl_x' is given twice"});
  // The same key in two objects is no repeat.
  write_text("transforms.json", j_.dump(2));
  EXPECT_EQ(info().code, 0);
}

// Sweep 26: a 100 MB array ran the parse out of memory ("out of memory", no file named); its
// values are counted before nlohmann builds the tree.
TEST_F(BadInput, TooManyJsonValuesAreRefusedBeforeParsing) {
  std::string zeros;
  zeros.reserve(2 * (kMaxJsonValues + 10));
  for (size_t i = 0; i <= kMaxJsonValues; ++i) zeros += "0,";
  j_["extra"] = "X";
  std::string text = j_.dump();
  text.replace(text.find("\"X\""), 3, "[" + zeros + "0]");
  write_text("transforms.json", text);
  expect_refused(info(), "transforms.json", {"more than 2097152 JSON values", "'extra["});
}

TEST_F(BadInput, NaNTextIsMalformed) {
  std::string text = j_.dump(2);
  text.replace(text.find("\"fl_x\": ") + 8, 1, "NaN, \"x\": 1");
  write_text("transforms.json", text);
  expect_refused(info(), "transforms.json", {"malformed"});
}

TEST_F(BadInput, MissingFrames) {
  j_.erase("frames");
  write_json();
  expect_refused(info(), "transforms.json", {"missing 'frames'"});
}

TEST_F(BadInput, EmptyFrames) {
  j_["frames"] = json::array();
  write_json();
  expect_refused(info(), "transforms", {"no scans", "no frames"});
}

TEST_F(BadInput, MissingPerFrameKeys) {
  for (const char* key : {"file_path", "transform_matrix", "depth_file_path"}) {
    SetUp();
    frame(1).erase(key);
    write_json();
    SCOPED_TRACE(key);
    expect_refused(info(), "transforms.json", {"missing"});
    EXPECT_NE(info().err.find(key), std::string::npos);
    EXPECT_NE(info().err.find("frame 1"), std::string::npos);
  }
}

TEST_F(BadInput, MissingIntrinsics) {
  for (const char* key : {"fl_x", "fl_y", "cx", "cy"}) frame(0).erase(key);
  write_json();
  expect_refused(info(), "transforms.json", {"missing"});
  SetUp();
  for (const char* key : {"fl_x", "fl_y"}) frame(0)["depth_intrinsics"].erase(key);
  write_json();
  expect_refused(info(), "transforms.json", {"missing"});
}

TEST_F(BadInput, WrongTypes) {
  const std::vector<std::pair<std::function<void(json&)>, const char*>> cases = {
      {[](json& j) { j["frames"][0]["fl_x"] = "15"; }, "fl_x"},
      {[](json& j) { j["frames"][0]["w"] = json::array({16}); }, "'w'"},
      {[](json& j) { j["frames"][0]["transform_matrix"] = json::object(); }, "transform_matrix"},
      {[](json& j) { j["frames"][0]["transform_matrix"][1] = "row"; }, "transform_matrix"},
      {[](json& j) { j["frames"][0]["transform_matrix"][2][2] = "1"; }, "transform_matrix"},
      {[](json& j) { j["frames"][0]["file_path"] = 7; }, "file_path"},
      {[](json& j) { j["frames"][0]["depth_intrinsics"] = json::array(); }, "depth_intrinsics"},
      {[](json& j) { j["frames"][0]["range_noise"] = 0.01; }, "range_noise"},
      {[](json& j) { j["frames"][0]["depth_type"] = 1; }, "depth_type"},
      {[](json& j) { j["frames"] = json::object(); }, "frames"},
      {[](json& j) { j["frames"][1] = "images/b.png"; }, "frame 1"},
  };
  for (const auto& [mutate, key] : cases) {
    SetUp();
    mutate(j_);
    write_json();
    SCOPED_TRACE(key);
    const auto r = info();
    expect_refused(r, "transforms.json", {"must be", "expected"});
    EXPECT_NE(r.err.find(key), std::string::npos) << r.err;
  }
}

TEST_F(BadInput, NonIntegerOrHugeImageSize) {
  for (const json& v : {json(16.5), json(1e300), json(-16), json(0)}) {
    SetUp();
    frame(0)["w"] = v;
    write_json();
    SCOPED_TRACE(v.dump());
    expect_refused(info(), "transforms.json", {"'w'"});
  }
}

// A range noise of 1e300 overflowed sigma^2 to infinity and register printed NaN losses, exit 0.
TEST_F(BadInput, AbsurdRangeNoiseIsRefused) {
  for (const json& v : {json(1e300), json(101.0), json(-0.001)}) {
    SetUp();
    frame(0)["range_noise"] = {{"sigma0", 0.002}, {"sigma1", v}};
    write_json();
    SCOPED_TRACE(v.dump());
    const auto r = info();
    expect_refused(r, "transforms.json", {"'range_noise.sigma1' must be a number in [0, 100]"});
  }
}

TEST_F(BadInput, HugeNumberIsNotFinite) {
  // nlohmann reads 1e999 as a double overflowing to infinity: a number, but not finite.
  std::string text = j_.dump(2);
  const size_t at = text.find("\"fl_x\": ") + 8;
  text.replace(at, text.find(',', at) - at, "1e999");
  write_text("transforms.json", text);
  expect_refused(info(), "transforms.json", {"finite"});
}

TEST_F(BadInput, InfiniteValueInMatrix) {
  std::string text = j_.dump();
  const size_t at = text.find("\"transform_matrix\":[[") + 21;
  text.replace(at, text.find(',', at) - at, "-1e999");
  write_text("transforms.json", text);
  expect_refused(info(), "transforms.json", {"infinite", "finite"});
  SetUp();
  frame(0)["transform_matrix"][0][3] = nullptr;  // what a NaN becomes in many JSON writers
  write_json();
  expect_refused(info(), "transforms.json", {"number"});
}

TEST_F(BadInput, NonRigidAndSingularMatrices) {
  const std::vector<std::pair<json, const char*>> cases = {
      {json{{2, 0, 0, 0}, {0, 2, 0, 0}, {0, 0, 2, 0}, {0, 0, 0, 1}}, "scale"},
      {json{{1, 0.5, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}, "shear"},
      {json{{-1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}, "reflection"},
      {json{{0, 0, 0, 1}, {0, 0, 0, 2}, {0, 0, 0, 3}, {0, 0, 0, 1}}, "singular"},
      {json{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 1}}, "singular"},
      {json{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 1, 1}}, "last row"},
      {json{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, "4x4"},
  };
  for (const auto& [m, word] : cases) {
    SetUp();
    frame(1)["transform_matrix"] = m;
    write_json();
    SCOPED_TRACE(word);
    expect_refused(info(), "transforms.json", {word});
  }
  SetUp();  // depth_to_color is checked the same way
  frame(0)["depth_to_color"] = json{{1, 0, 0, 0}, {0, -1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  write_json();
  expect_refused(info(), "transforms.json", {"reflection"});
}

// The renderer works in float world coordinates: a pose or ranges that put points beyond 1e8 m
// would become inf there and draw nothing. Geographic coordinates (UTM, ~5e6 m) still load.
TEST_F(BadInput, PosesAndRangesBeyondFloatRangeAreRefused) {
  frame(1)["transform_matrix"][0][3] = 1e300;
  write_json();
  expect_refused(info(), "transforms.json", {"beyond"});
  // Depth beyond that is a "no return" sentinel (FLT_MAX, 3e38): read as no return, with a warning.
  SetUp();
  save_exr(dir_ / "depth" / "a.exr", ImageF(16, 12, 1, 3e38f));
  test::CmdResult r = info();
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("beyond"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("a.exr"), std::string::npos) << r.err;
  save_exr(dir_ / "depth" / "b.exr", ImageF(16, 12, 1, std::numeric_limits<float>::max()));
  expect_refused(info(), "ds", {"no scan has a valid depth sample"});
  // UTM-sized coordinates load without a warning (renders are exact there: GpuScans'
  // render origin); a PLY export warns about its float vertices.
  SetUp();
  for (size_t i = 0; i < 2; ++i) {
    frame(i)["transform_matrix"][0][3] = 5.0e5;
    frame(i)["transform_matrix"][1][3] = 5.2e6;
  }
  write_json();
  r = info();
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  const fs::path ply = dir_.parent_path() / "far.ply";
  r = test::run_cli("export " + test::shell_quote(dir_.string()) + " --ply " + test::shell_quote(ply.string()));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("PLY's float coordinates resolve only"), std::string::npos) << r.err;
}

TEST_F(BadInput, TrajectoryOptionOutsideRedwoodIsRefused) {
  expect_refused(info("--trajectory " + test::shell_quote((dir_ / "none.log").string())), "ds", {"--trajectory"});
}

TEST_F(BadInput, NonPositiveFocalLengths) {
  const std::vector<std::function<void(json&)>> cases = {
      [](json& j) { j["frames"][0]["fl_x"] = 0; },
      [](json& j) { j["frames"][0]["fl_y"] = -15; },
      [](json& j) { j["frames"][1]["depth_intrinsics"]["fl_x"] = -1; },
  };
  for (const auto& mutate : cases) {
    SetUp();
    mutate(j_);
    write_json();
    expect_refused(info(), "transforms.json", {"focal length"});
  }
  SetUp();
  for (const char* key : {"fl_x", "fl_y", "cx", "cy"}) frame(0).erase(key);
  frame(0)["camera_angle_x"] = 0.0;
  write_json();
  expect_refused(info(), "transforms.json", {"camera_angle_x"});
}

TEST_F(BadInput, SizeDisagreesWithColourImage) {
  frame(0)["w"] = 20;
  write_json();
  const auto r = info();
  expect_refused(r, "a.png", {"20x12"});
  EXPECT_NE(r.err.find("16x12"), std::string::npos) << r.err;
}

TEST_F(BadInput, DepthIntrinsicsSizeDisagreesWithDepthImage) {
  frame(1)["depth_intrinsics"]["h"] = 24;
  write_json();
  const auto r = info();
  expect_refused(r, "b.exr", {"16x24"});
  EXPECT_NE(r.err.find("16x12"), std::string::npos) << r.err;
}

TEST_F(BadInput, UnknownDepthTypeAndModel) {
  frame(0)["depth_type"] = "disparity";
  write_json();
  expect_refused(info(), "transforms.json", {"unknown depth_type 'disparity'"});
  SetUp();
  j_["depth_model"] = "fisheye";
  write_json();
  expect_refused(info(), "transforms.json", {"unknown depth_model 'fisheye'"});
  SetUp();
  frame(0)["camera_model"] = "FISHEYE";
  write_json();
  expect_refused(info(), "transforms.json", {"camera_model"});
}

TEST_F(BadInput, NonPositiveOrNonFiniteDepthScale) {
  for (const char* v : {"0", "-0.001", "1e999", "\"0.001\""}) {
    SetUp();
    std::string text = j_.dump();
    const std::string key = "\"depth_unit_scale_factor\":";
    const size_t at = text.find(key) + key.size();
    text.replace(at, text.find_first_of(",}", at) - at, v);
    write_text("transforms.json", text);
    SCOPED_TRACE(v);
    expect_refused(info(), "transforms.json", {"depth_unit_scale_factor"});
  }
}

TEST_F(BadInput, TransformsJsonIsAFolder) {
  fs::remove(dir_ / "transforms.json");
  fs::create_directory(dir_ / "transforms.json");
  expect_refused(info(), "transforms.json", {"folder"});
}

// A dataset with a ground-truth view, whose transforms_test.json the tests break.
class BadTestViews : public BadInput {
 protected:
  void SetUp() override {
    BadInput::SetUp();
    t_ = {{"frames", json::array({json{{"file_path", "images/a.png"},
                                        {"depth_file_path", "depth/a.exr"},
                                        {"transform_matrix", frame(0)["transform_matrix"]}}})}};
    write_test_json();
  }
  void write_test_json() const { write_text("transforms_test.json", t_.dump(2)); }
  json t_;
};

TEST_F(BadTestViews, ValidTestViewLoads) {
  const auto r = info("--json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["test_views"].size(), 1u);
}

// A view listed twice would count twice in eval's means: refused, naming both frames.
TEST_F(BadTestViews, RepeatedViewIsRefused) {
  t_["frames"].push_back(t_["frames"][0]);
  t_["frames"][1]["file_path"] = "./images/a.png";
  write_test_json();
  expect_refused(info(), "transforms_test.json", {"frame 1 repeats frame 0 (./images/a.png)", "ground-truth image"});
}

// Sweep 15 (B10): a view with its own camera_angle_x takes w and h from its image, not from
// transforms.json's top level (intrinsics come as a set from the nearest level defining a camera).
TEST_F(BadTestViews, OwnCameraAngleTakesTheImageSize) {
  j_["w"] = 99;  // the scans' frames give their own w and h, which win
  j_["h"] = 77;
  write_json();
  t_["frames"][0]["camera_angle_x"] = 1.0;
  write_test_json();
  const auto r = info("--json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["test_views"].size(), 1u);
}

// A mask of another size than the view's image is refused; keys of a scan's range sensor are
// warned about once each, as they mean nothing for a ground-truth view.
TEST_F(BadTestViews, MaskSizeIsCheckedAndScanOnlyKeysAreWarnedAbout) {
  t_["frames"][0]["mask_path"] = "images/b.png";
  write_test_json();
  const auto ok = info("--json");
  ASSERT_EQ(ok.code, 0) << ok.err;  // the fixture's images share one size
  t_["frames"][0]["range_noise"] = {{"sigma0", 0.01}, {"sigma1", 0}};
  t_["depth_model"] = "spherical";
  write_test_json();
  const auto w = info();
  EXPECT_EQ(w.code, 0) << w.err;
  EXPECT_NE(w.err.find("'range_noise' describes a scan's range sensor and is ignored for test views"), std::string::npos) << w.err;
  EXPECT_NE(w.err.find("'depth_model' describes"), std::string::npos) << w.err;
  EXPECT_EQ(std::count(w.err.begin(), w.err.end(), '\n'), 2) << w.err;
  write_text("images/small.png", test::encode_with_opencv(".png", 2, 2, CV_8UC1, 255));
  t_["frames"][0]["mask_path"] = "images/small.png";
  write_test_json();
  expect_refused(info(), "small.png", {"mask is 2x2 but a.png is"});
  t_["frames"][0]["mask_path"] = t_["frames"][0]["file_path"];  // the view's own ground truth
  write_test_json();
  expect_refused(info(), "a.png", {"colour image (file_path)"});
}

// transforms_test.json given as the dataset would make the ground truth the scans (and eval
// score them against themselves): refused, saying what to pass instead.
TEST_F(BadTestViews, TestViewsFileAsTheDatasetIsRefused) {
  const fs::path t = dir_ / "transforms_test.json";
  const auto r = test::run_cli("info " + test::shell_quote(t.string()));
  expect_refused(r, "transforms_test.json", {"holds the test views"});
  EXPECT_NE(r.err.find("pass the dataset's folder or its transforms.json"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  const std::string e = test::error_of([&] { load_dataset(t); });
  EXPECT_NE(e.find("holds the test views"), std::string::npos) << e;
  // transforms.json itself still names the dataset.
  const auto ok = test::run_cli("info --json " + test::shell_quote((dir_ / "transforms.json").string()));
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_EQ(json::parse(ok.out)["test_views"].size(), 1u);
}

// Sweep 26: a broken link in place of transforms_test.json read as "no test views", and eval
// then evaluated leave-one-out without a word.
TEST_F(BadTestViews, BrokenLinkIsAnErrorNotAbsent) {
  fs::remove(dir_ / "transforms_test.json");
  fs::create_symlink(dir_ / "nowhere.json", dir_ / "transforms_test.json");
  expect_refused(info(), "transforms_test.json", {"broken symbolic link"});
}

TEST_F(BadTestViews, Malformed) {
  write_text("transforms_test.json", "{\"frames\": [");
  expect_refused(info(), "transforms_test.json", {"truncated", "malformed"});
}

TEST_F(BadTestViews, MissingKeysAndBadMatrix) {
  t_["frames"][0].erase("transform_matrix");
  write_test_json();
  expect_refused(info(), "transforms_test.json", {"missing 'transform_matrix'"});
  SetUp();
  t_["frames"][0]["transform_matrix"][0][0] = 3;
  write_test_json();
  expect_refused(info(), "transforms_test.json", {"rigid", "scale"});
}

TEST_F(BadTestViews, MissingOrBrokenFiles) {
  t_["frames"][0]["file_path"] = "images/none.png";
  write_test_json();
  expect_refused(info(), "none.png", {"not found"});
  SetUp();
  const std::string png = read("images/a.png");
  write_text("images/t.png", png.substr(0, png.size() - 20));
  t_["frames"][0]["file_path"] = "images/t.png";
  write_test_json();
  expect_refused(info(), "t.png", {"truncated"});
  SetUp();
  const std::string exr = read("depth/a.exr");
  write_text("depth/t.exr", exr.substr(0, exr.size() - 8));
  t_["frames"][0]["depth_file_path"] = "depth/t.exr";
  write_test_json();
  expect_refused(info(), "t.exr", {"truncated"});
  SetUp();
  t_["frames"][0]["depth_file_path"] = "images/b.png";  // 8-bit RGB: not a depth image
  write_test_json();
  expect_refused(info(), "b.png", {"8-bit"});
  SetUp();
  t_["frames"][0]["w"] = 99;
  write_test_json();
  expect_refused(info(), "a.png", {"99x"});
}
