// Broken, missing or unsuitable image files named by a valid transforms.json: refused with a
// short message naming the file, before any allocation by a header's claimed size.
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <zlib.h>

#include "bad_input_fixture.h"
#include "texel/io/dataset.h"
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

// Sweep 26: a PFM with rows beyond those its header gives loaded (the header's size is likely wrong).
TEST_F(BadInput, PfmWithMoreRowsThanItsHeaderIsRefused) {
  frame(0)["depth_file_path"] = "depth/c.pfm";
  write_json();
  write_text("depth/c.pfm", pfm(2.0f));
  ASSERT_EQ(info().code, 0) << info().err;
  write_text("depth/c.pfm", pfm(2.0f) + std::string(16 * 4, '\0'));
  expect_refused(info(), "c.pfm", {"bytes after the 16x12 pixels"});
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
    expect_refused(info(), fs::path(rel).filename().string(), {"3 channels; range or z-depth needs 1"});
  }
  SetUp();  // and the converse: a one-channel file for depth_model xyz
  frame(0)["depth_model"] = "xyz";
  write_json();
  expect_refused(info(), "a.exr", {"1 channel; depth_model 'xyz' needs 3 (x, y, z)"});
}

TEST_F(BadInput, MaskSizeDisagrees) {
  frame(0)["mask_path"] = "images/m.png";
  write_json();
  write_text("images/m.png", encode_with_opencv(".png", 5, 7, CV_8UC1, 255));
  expect_refused(info(), "m.png", {"5x7"});
}

// A mask naming the frame's own colour or depth image is a slip, refused rather than read as a
// mask that keeps (nearly) every sample.
TEST_F(BadInput, MaskThatIsTheFramesOwnImage) {
  frame(0)["mask_path"] = frame(0)["file_path"];
  write_json();
  expect_refused(info(), "a.png", {"colour image (file_path)"});
  SetUp();
  frame(0)["mask_path"] = "./" + frame(0)["depth_file_path"].get<std::string>();  // another spelling of it
  write_json();
  expect_refused(info(), "a.exr", {"depth image (depth_file_path)"});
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
  // 1e2 is 100 as well (it was read as 1); a value that is no count is an error, not ignored.
  setenv("TEXEL_MAX_IMAGE_PIXELS", "1e2", 1);
  const auto exponent = test::run_cli("info " + test::shell_quote(dir_.string()));
  setenv("TEXEL_MAX_IMAGE_PIXELS", "abc", 1);
  const auto bad = test::run_cli("info " + test::shell_quote(dir_.string()));
  unsetenv("TEXEL_MAX_IMAGE_PIXELS");
  expect_refused(limited, "a.png", {"limit of 100"});
  expect_refused(exponent, "a.png", {"limit of 100 "});
  expect_refused(bad, "TEXEL_MAX_IMAGE_PIXELS", {"'abc' is not a pixel count"});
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

// QA sweep: a corrupt image gives texel's one line and nothing else (no "libpng error:" or
// OpenCV assertion dump before it), and a JPEG cut short is corrupt, not grey pixels.
TEST_F(BadInput, CorruptImagesPrintOnlyTexelsLine) {
  auto one_line = [](const test::CmdResult& r) {
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.find("libpng"), std::string::npos) << r.err;
    EXPECT_TRUE(r.err.starts_with("texel info: error: ")) << r.err;
  };
  // PNG: bytes flipped in the middle of the image data (a CRC error).
  std::string png = read("images/b.png");
  for (size_t k = png.size() / 2; k < png.size() / 2 + 20 && k + 16 < png.size(); ++k) png[k] ^= static_cast<char>(0xA5);
  write_text("images/b.png", png);
  auto r = info();
  expect_refused(r, "b.png", {"cannot decode PNG"});
  one_line(r);
  // PNG with valid CRCs over a broken deflate stream.
  SetUp();
  cv::Mat noise(12, 16, CV_8UC3);
  cv::randu(noise, 0, 255);
  std::vector<uchar> buf;
  ASSERT_TRUE(cv::imencode(".png", noise, buf));
  std::string p2(buf.begin(), buf.end());
  const size_t idat = p2.find("IDAT");
  ASSERT_NE(idat, std::string::npos);
  uint32_t len = 0;
  for (int i = 0; i < 4; ++i) len = (len << 8) | static_cast<unsigned char>(p2[idat - 4 + i]);
  for (size_t k = idat + 4 + 2; k < idat + 4 + len; ++k) p2[k] = static_cast<char>(0xFF);
  const uLong crc = crc32(crc32(0, nullptr, 0), reinterpret_cast<const Bytef*>(p2.data() + idat), len + 4);
  for (int i = 0; i < 4; ++i) p2[idat + 4 + len + i] = static_cast<char>((crc >> (24 - 8 * i)) & 0xFF);
  write_text("images/a.png", p2);
  r = info();
  expect_refused(r, "a.png", {"cannot decode PNG"});
  one_line(r);
  // JPEG: the first half and the end-of-image marker (libjpeg fills the rest with grey).
  SetUp();
  cv::Mat big(96, 128, CV_8UC3);
  cv::randu(big, 0, 255);
  ASSERT_TRUE(cv::imencode(".jpg", big, buf));
  std::string jpg(buf.begin(), buf.end());
  jpg = jpg.substr(0, jpg.size() / 2) + jpg.substr(jpg.size() - 2);
  frame(0)["file_path"] = "images/c.jpg";
  frame(0).erase("w");
  frame(0).erase("h");
  frame(0)["fl_x"] = 120;
  frame(0)["fl_y"] = 120;
  frame(0)["cx"] = 64;
  frame(0)["cy"] = 48;
  write_json();
  write_text("images/c.jpg", jpg);
  r = info();
  expect_refused(r, "c.jpg", {"corrupt JPEG image: Corrupt JPEG data: premature end of data segment"});
  one_line(r);
  // PFM whose scale is 0 (or not a number): refused from the header.
  for (const char* scale : {"0", "nan", "inf"}) {
    SCOPED_TRACE(scale);
    SetUp();
    std::string d = pfm(2.0f);
    d.replace(d.find("-1.0"), 4, scale);
    write_text("depth/c.pfm", d);
    frame(1)["depth_file_path"] = "depth/c.pfm";
    write_json();
    r = info();
    expect_refused(r, "c.pfm", {"PFM with invalid scale"});
    one_line(r);
  }
}

// PNG and JPEG go through texel's own libpng / libjpeg decoders: the pixels are OpenCV's.
TEST(ImageDecoders, SamePixelsAsOpenCv) {
  const fs::path dir = test::temp_dir();
  struct Case {
    const char* ext;
    int type;
  };
  for (const Case& c : {Case{".png", CV_8UC3}, Case{".png", CV_8UC4}, Case{".png", CV_8UC1}, Case{".png", CV_16UC3},
                        Case{".jpg", CV_8UC3}, Case{".jpg", CV_8UC1}}) {
    SCOPED_TRACE(std::string(c.ext) + " type " + std::to_string(c.type));
    cv::Mat m(37, 53, c.type);
    cv::randu(m, 0, CV_MAT_DEPTH(c.type) == CV_16U ? 65535 : 255);
    std::vector<uchar> buf;
    ASSERT_TRUE(cv::imencode(c.ext, m, buf));
    const fs::path p = dir / (std::string("x") + c.ext);
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(buf.size()));
    cv::Mat ref = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
    if (ref.depth() == CV_16U) ref.convertTo(ref, CV_8U, 1.0 / 257.0);
    cv::Mat rgb;
    if (ref.channels() == 1) cv::cvtColor(ref, rgb, cv::COLOR_GRAY2RGB);
    else if (ref.channels() == 3) cv::cvtColor(ref, rgb, cv::COLOR_BGR2RGB);
    else cv::cvtColor(ref, rgb, cv::COLOR_BGRA2RGB);
    const ImageU8 img = load_color(p);
    ASSERT_EQ(img.w, rgb.cols);
    ASSERT_EQ(img.h, rgb.rows);
    ASSERT_EQ(img.c, 3);
    EXPECT_EQ(std::memcmp(img.data.data(), rgb.data, img.data.size()), 0);
    // As a mask, a pixel is valid where any colour channel (alpha aside) is non-zero, at any bit depth.
    const ImageU8 mask = load_mask(p);
    const cv::Mat raw = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(mask.w, raw.cols);
    size_t wrong = 0, valid = 0;
    for (int y = 0; y < raw.rows; ++y)
      for (int x = 0; x < raw.cols; ++x) {
        bool any = false;
        for (int ch = 0; ch < std::min(raw.channels(), 3); ++ch)
          any |= (raw.depth() == CV_16U ? raw.ptr<uint16_t>(y)[x * raw.channels() + ch]
                                        : raw.ptr<uint8_t>(y)[x * raw.channels() + ch]) != 0;
        wrong += any != (mask.at(x, y) != 0);
        valid += any;
      }
    EXPECT_EQ(wrong, 0u);
    EXPECT_GT(valid, 0u);
  }
  // 16-bit depth keeps its values.
  cv::Mat d(12, 16, CV_16UC1);
  cv::randu(d, 1, 65534);
  std::vector<uchar> buf;
  ASSERT_TRUE(cv::imencode(".png", d, buf));
  std::ofstream(dir / "d.png", std::ios::binary).write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(buf.size()));
  const DepthImage di = load_depth(dir / "d.png", 1.0);
  ASSERT_TRUE(di.integer);
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 16; ++x) ASSERT_EQ(di.values.at(x, y), static_cast<float>(d.at<uint16_t>(y, x)));
}

// OpenCV's EXR decoder throws on a header it cannot read (here a channel of pixel type 7), and
// cv::imdecode then writes its own "imdecode_(...): can't read header" line to std::cerr.
TEST_F(BadInput, UnreadableExrHeaderIsOneLine) {
  std::string exr = read("depth/b.exr");
  const std::string chlist("channels\0chlist\0", 16);
  const size_t at = exr.find(chlist);
  ASSERT_NE(at, std::string::npos);
  const size_t name = at + chlist.size() + 4;  // past the attribute's size
  const size_t type = exr.find('\0', name) + 1;  // the first channel's pixel type (int32)
  ASSERT_LT(type + 4, exr.size());
  exr[type] = 7;
  write_text("depth/b.exr", exr);
  const auto r = info();
  expect_refused(r, "b.exr", {"cannot decode EXR"});
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.find("imdecode"), std::string::npos) << r.err;
}

// FORMAT.md: a mask is valid where non-zero, at any bit depth (a 16-bit 255 was once read as 0).
TEST_F(BadInput, SixteenBitMaskOfSmallValuesKeepsEveryReturn) {
  const size_t unmasked = load_dataset(dir_).scans[0].valid_count();
  ASSERT_GT(unmasked, 0u);
  write_text("images/a_mask.png", encode_with_opencv(".png", 16, 12, CV_16UC1, 255));
  frame(0)["mask_path"] = "images/a_mask.png";
  write_json();
  EXPECT_EQ(load_dataset(dir_).scans[0].valid_count(), unmasked);
  // A 16-bit colour mask is valid where any colour channel is non-zero: (0, 0, 1) counts.
  cv::Mat colour(12, 16, CV_16UC3, cv::Scalar(1, 0, 0));  // OpenCV's BGR: blue 1
  colour.at<cv::Vec3w>(0, 0) = cv::Vec3w(0, 0, 0);          // one pixel masked out
  std::vector<uchar> buf;
  ASSERT_TRUE(cv::imencode(".png", colour, buf));
  write_text("images/a_mask.png", std::string(buf.begin(), buf.end()));
  const TexelModel m = load_dataset(dir_);
  EXPECT_EQ(m.scans[0].valid_count(), unmasked - 1);
  // The same rule at 8 bits: (0, 0, 1) is valid, though OpenCV's grey of it rounds to 0.
  cv::Mat colour8(12, 16, CV_8UC3, cv::Scalar(1, 0, 0));
  colour8.at<cv::Vec3b>(0, 0) = cv::Vec3b(0, 0, 0);
  ASSERT_TRUE(cv::imencode(".png", colour8, buf));
  write_text("images/a_mask.png", std::string(buf.begin(), buf.end()));
  EXPECT_EQ(load_dataset(dir_).scans[0].valid_count(), unmasked - 1);
}
