// Broken, missing or unsuitable image files named by a valid transforms.json: refused with a
// short message naming the file, before any allocation by a header's claimed size.
#include <cstring>
#include <fstream>

#include <opencv2/core.hpp>

#include "bad_input_fixture.h"
#include "texel/io/image_io.h"

using namespace texel;
using test::BadInput;
using test::encode_with_opencv;
using test::expect_refused;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

void put_le32(std::string& s, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) s[at + i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}

// A 16x12 one-channel float PFM holding `value`.
std::string pfm(float value, int w = 16, int h = 12) {
  std::string s = "Pf\n" + std::to_string(w) + " " + std::to_string(h) + "\n-1.0\n";
  std::vector<float> v(static_cast<size_t>(w) * h, value);
  s.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
  return s;
}

// Sets the TIFF's ImageWidth/ImageLength (little-endian file as OpenCV writes it) to LONG w, h.
void tiff_claim_size(std::string& t, uint32_t w, uint32_t h) {
  ASSERT_EQ(t.substr(0, 2), "II");
  uint32_t ifd = 0;
  std::memcpy(&ifd, t.data() + 4, 4);
  uint16_t count = 0;
  std::memcpy(&count, t.data() + ifd, 2);
  int patched = 0;
  for (uint16_t i = 0; i < count; ++i) {
    const size_t e = ifd + 2 + size_t(i) * 12;
    uint16_t tag = 0;
    std::memcpy(&tag, t.data() + e, 2);
    if (tag != 256 && tag != 257) continue;
    t[e + 2] = 4;  // type LONG, one value
    t[e + 3] = 0;
    put_le32(t, e + 4, 1);
    put_le32(t, e + 8, tag == 256 ? w : h);
    ++patched;
  }
  ASSERT_EQ(patched, 2);
}

}  // namespace

TEST_F(BadInput, MissingImageFiles) {
  fs::remove(dir_ / "images" / "b.png");
  expect_refused(info(), "b.png", {"not found"});
  SetUp();
  fs::remove(dir_ / "depth" / "a.exr");
  expect_refused(info(), "a.exr", {"not found"});
  SetUp();
  frame(0)["mask_path"] = "masks/a.png";
  write_json();
  expect_refused(info(), "a.png", {"not found"});
}

TEST_F(BadInput, FolderWhereAFileShouldBe) {
  fs::remove(dir_ / "depth" / "b.exr");
  fs::create_directory(dir_ / "depth" / "b.exr");
  expect_refused(info(), "b.exr", {"folder"});
}

TEST_F(BadInput, ZeroByteImages) {
  write_text("images/a.png", "");
  expect_refused(info(), "a.png", {"empty"});
  SetUp();
  write_text("depth/b.exr", "");
  expect_refused(info(), "b.exr", {"empty"});
}

TEST_F(BadInput, NotAnImage) {
  write_text("images/a.png", "this is a text file, not a PNG image at all");
  expect_refused(info(), "a.png", {"unknown image format"});
}

// Each format cut at several points: inside the header, inside the pixel data, just before the end.
TEST_F(BadInput, TruncatedImagesEveryFormat) {
  struct Case {
    const char* rel;      // file to write (and name in the JSON)
    const char* key;      // JSON key to point at it
    std::string bytes;    // a valid file of that format
  };
  const std::vector<Case> cases = {
      {"images/c.png", "file_path", read("images/a.png")},
      {"images/c.jpg", "file_path", encode_with_opencv(".jpg", 16, 12, CV_8UC3, 90)},
      {"images/c.tiff", "file_path", encode_with_opencv(".tiff", 16, 12, CV_8UC3, 90)},
      {"depth/c.exr", "depth_file_path", read("depth/a.exr")},
      {"depth/c.png", "depth_file_path", encode_with_opencv(".png", 16, 12, CV_16UC1, 2000)},
      {"depth/c.pfm", "depth_file_path", pfm(2.0f)},
      {"depth/c.tiff", "depth_file_path", encode_with_opencv(".tiff", 16, 12, CV_32FC1, 2.0)},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.rel);
    SetUp();
    frame(0)[c.key] = c.rel;
    write_json();
    write_text(c.rel, c.bytes);
    ASSERT_EQ(info().code, 0) << "the intact file must load: " << info().err;
    for (const size_t keep : {size_t(10), c.bytes.size() / 2, c.bytes.size() - 4}) {
      SCOPED_TRACE(keep);
      write_text(c.rel, c.bytes.substr(0, keep));
      expect_refused(info(), fs::path(c.rel).filename().string(), {"truncated", "corrupt"});
    }
  }
}

TEST_F(BadInput, CorruptPixelDataIsOneLine) {
  // Intact headers and end markers, garbage in between: the codec fails, quietly.
  std::string png = read("images/a.png");
  for (size_t i = 41; i + 20 < png.size(); ++i) png[i] = static_cast<char>(png[i] ^ 0x5A);
  write_text("images/a.png", png);
  expect_refused(info(), "a.png", {"decode", "corrupt"});
  SetUp();
  std::string jpg = encode_with_opencv(".jpg", 16, 12, CV_8UC3, 90);
  for (size_t i = jpg.size() - 40; i + 2 < jpg.size(); ++i) jpg[i] = static_cast<char>(0xFF);
  frame(0)["file_path"] = "images/c.jpg";
  write_json();
  write_text("images/c.jpg", jpg);
  const auto r = info();
  // libjpeg may recover from a damaged scan (grey pixels); either way nothing but texel's own
  // lines may reach stderr.
  if (r.code == 0) EXPECT_EQ(r.err, "");
  else expect_refused(r, "c.jpg", {"decode", "corrupt"});
}

TEST_F(BadInput, EightBitDepth) {
  frame(0)["depth_file_path"] = "depth/c.png";
  write_json();
  write_text("depth/c.png", encode_with_opencv(".png", 16, 12, CV_8UC1, 20));
  expect_refused(info(), "c.png", {"8-bit"});
  SetUp();
  frame(0)["depth_file_path"] = "depth/c.tiff";
  write_json();
  write_text("depth/c.tiff", encode_with_opencv(".tiff", 16, 12, CV_8UC1, 20));
  expect_refused(info(), "c.tiff", {"8-bit"});
  SetUp();
  frame(0)["depth_file_path"] = "images/b.jpg";
  write_json();
  write_text("images/b.jpg", encode_with_opencv(".jpg", 16, 12, CV_8UC1, 20));
  expect_refused(info(), "b.jpg", {"JPEG"});
}

TEST_F(BadInput, MultiChannelDepth) {
  const std::vector<std::pair<const char*, std::string>> cases = {
      {"depth/c.png", encode_with_opencv(".png", 16, 12, CV_16UC3, 2000)},
      {"depth/c.tiff", encode_with_opencv(".tiff", 16, 12, CV_32FC3, 2.0)},
      {"depth/c.pfm", [] {
         std::string s = "PF\n16 12\n-1.0\n";
         s.append(16 * 12 * 3 * sizeof(float), '\0');
         return s;
       }()},
  };
  for (const auto& [rel, bytes] : cases) {
    SCOPED_TRACE(rel);
    SetUp();
    frame(0)["depth_file_path"] = rel;
    write_json();
    write_text(rel, bytes);
    expect_refused(info(), fs::path(rel).filename().string(), {"3 channels"});
  }
  SetUp();  // and the converse: a one-channel file for depth_model xyz
  frame(0)["depth_model"] = "xyz";
  write_json();
  expect_refused(info(), "a.exr", {"1 channel"});
}

TEST_F(BadInput, MaskSizeDisagrees) {
  frame(0)["mask_path"] = "images/m.png";
  write_json();
  write_text("images/m.png", encode_with_opencv(".png", 5, 7, CV_8UC1, 255));
  expect_refused(info(), "m.png", {"5x7"});
}

TEST_F(BadInput, AbsurdHeaderDimensionsEveryFormat) {
  std::string png = read("images/a.png");
  for (int off : {16, 20}) put_le32(png, off, 0x60EA0000u);  // big-endian 60000
  std::string jpg = encode_with_opencv(".jpg", 16, 12, CV_8UC3, 90);
  const size_t sof = jpg.find("\xFF\xC0");
  ASSERT_NE(sof, std::string::npos);
  for (size_t k : {sof + 5, sof + 6, sof + 7, sof + 8}) jpg[k] = static_cast<char>(0xFF);  // 65535 x 65535
  std::string exr = read("depth/a.exr");
  const size_t dw = exr.find(std::string("dataWindow\0box2i\0", 17));
  ASSERT_NE(dw, std::string::npos);
  put_le32(exr, dw + 17 + 4 + 8, 999999);  // xMax
  put_le32(exr, dw + 17 + 4 + 12, 999999);  // yMax
  std::string tiff = encode_with_opencv(".tiff", 16, 12, CV_32FC1, 2.0);
  tiff_claim_size(tiff, 60000, 60000);
  std::string pfm_big = "Pf\n60000 60000\n-1.0\n" + std::string(64, '\0');

  const std::vector<std::pair<const char*, std::string>> cases = {
      {"images/a.png", png}, {"images/c.jpg", jpg}, {"depth/c.exr", exr}, {"depth/c.tiff", tiff}, {"depth/c.pfm", pfm_big}};
  for (const auto& [rel, bytes] : cases) {
    SCOPED_TRACE(rel);
    SetUp();
    frame(0)[std::string(rel).starts_with("images") ? "file_path" : "depth_file_path"] = rel;
    write_json();
    write_text(rel, bytes);
    const auto r = info();
    expect_refused(r, fs::path(rel).filename().string(), {"limit"});
    EXPECT_NE(r.err.find("x"), std::string::npos);
  }
}

TEST_F(BadInput, PixelLimitIsConfigurable) {
  // 16x12 = 192 pixels: over a limit of 100, set through the environment.
  const auto r = test::run_cli("info " + test::shell_quote(dir_.string()));
  ASSERT_EQ(r.code, 0);
  setenv("TEXEL_MAX_IMAGE_PIXELS", "100", 1);
  const auto limited = test::run_cli("info " + test::shell_quote(dir_.string()));
  unsetenv("TEXEL_MAX_IMAGE_PIXELS");
  expect_refused(limited, "a.png", {"limit of 100"});
}

TEST_F(BadInput, FailingCommandPrintsOnlyItsErrorUnlessVerbose) {
  fs::remove(dir_ / "depth" / "b.exr");
  const auto quiet = info();
  EXPECT_EQ(std::count(quiet.err.begin(), quiet.err.end(), '\n'), 1) << quiet.err;
  EXPECT_TRUE(quiet.err.starts_with("texel info: error: ")) << quiet.err;
  const auto verbose = info("-v");
  EXPECT_EQ(verbose.code, 1);
  EXPECT_GT(std::count(verbose.err.begin(), verbose.err.end(), '\n'), 1) << verbose.err;
  EXPECT_NE(verbose.err.find("texel info: error: "), std::string::npos) << verbose.err;
}
