// Image codecs: header probing, depth decoding rules, refusal of broken files.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "support/test_support.h"
#include "texel/core/error.h"
#include "texel/io/atomic_file.h"
#include "texel/io/image_io.h"

using namespace texel;
namespace fs = std::filesystem;

TEST(ImageIo, Png16DepthScaledAndNoReturnValues) {
  const fs::path p = test::temp_dir() / "d.png";
  ImageU16 img(4, 2, 1, 1500);
  img.at(1, 0) = 0;
  img.at(2, 0) = 65535;
  save_png16(p, img);
  const DepthImage d = load_depth(p, std::nullopt);
  EXPECT_TRUE(d.integer);
  EXPECT_FLOAT_EQ(d.values.at(0, 0), 1.5f);
  EXPECT_EQ(d.values.at(1, 0), 0.0f);
  EXPECT_EQ(d.values.at(2, 0), 0.0f);
  const DepthImage d2 = load_depth(p, 0.0002);  // TUM: 5000 units per metre
  EXPECT_FLOAT_EQ(d2.values.at(0, 0), 0.3f);
}

TEST(ImageIo, ExrFloatDepthRoundTrip) {
  const fs::path p = test::temp_dir() / "d.exr";
  ImageF img(3, 3, 1, 2.25f);
  img.at(1, 1) = std::numeric_limits<float>::quiet_NaN();
  save_exr(p, img);
  const DepthImage d = load_depth(p, std::nullopt);
  EXPECT_FALSE(d.integer);
  EXPECT_EQ(d.values.at(0, 0), 2.25f);
  EXPECT_EQ(d.values.at(1, 1), 0.0f);
}

// OpenEXR names depth Z; OpenCV reads a lone channel only as Y, R, G or B (others decode as 0).
TEST(ImageIo, ExrDepthInAChannelNamedZLoads) {
  const fs::path dir = test::temp_dir();
  save_exr(dir / "y.exr", ImageF(4, 3, 1, 1.75f));
  std::string bytes = read_file(dir / "y.exr");
  const std::string chlist("channels\0chlist\0", 16);
  const size_t name = bytes.find(chlist) + chlist.size() + 4;
  ASSERT_EQ(bytes.substr(name, 2), std::string("Y\0", 2));
  bytes[name] = 'Z';
  write_file_atomic(dir / "z.exr", bytes);
  const DepthImage d = load_depth(dir / "z.exr", std::nullopt);
  EXPECT_EQ(d.values.at(0, 0), 1.75f);
  EXPECT_EQ(d.values.at(3, 2), 1.75f);
  bytes[name] = 'R';  // OpenCV alone would make a lone R a 3-channel colour image
  write_file_atomic(dir / "r.exr", bytes);
  EXPECT_EQ(load_depth(dir / "r.exr", std::nullopt).values.at(1, 1), 1.75f);
  // A longer name cannot be renamed in place: refused, naming the channel, not read as no returns.
  // (The attribute's size grows with the name; the chunk offsets after the header are not moved,
  // but the name is checked before the image data is read.)
  std::string longer = bytes.substr(0, name) + "Depth.Z" + bytes.substr(name + 1);
  uint32_t size = 0;
  std::memcpy(&size, longer.data() + name - 4, 4);
  size += 6;
  std::memcpy(longer.data() + name - 4, &size, 4);
  write_file_atomic(dir / "long.exr", longer);
  try {
    (void)load_depth(dir / "long.exr", std::nullopt);
    ADD_FAILURE() << "a channel named Depth.Z was read";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("long.exr"), std::string::npos) << what;
    EXPECT_NE(what.find("Depth.Z"), std::string::npos) << what;
  }
}

TEST(ImageIo, PfmDepthLoads) {
  const fs::path p = test::temp_dir() / "d.pfm";
  std::ofstream f(p, std::ios::binary);
  f << "Pf\n2 2\n-1.0\n";
  const float v[4] = {1.0f, 2.0f, 3.0f, 4.0f};
  f.write(reinterpret_cast<const char*>(v), sizeof v);
  f.close();
  const DepthImage d = load_depth(p, std::nullopt);
  EXPECT_EQ(d.format, ImageFormat::Pfm);
  float sum = 0;
  for (float x : d.values.data) sum += x;
  EXPECT_FLOAT_EQ(sum, 10.0f);
}

TEST(ImageIo, ColourRgbOrder) {
  const fs::path p = test::temp_dir() / "c.png";
  ImageU8 img(2, 1, 3);
  img.at(0, 0, 0) = 255;  // red
  img.at(1, 0, 2) = 255;  // blue
  save_png(p, img);
  const ImageU8 r = load_color(p);
  EXPECT_EQ(r.at(0, 0, 0), 255);
  EXPECT_EQ(r.at(0, 0, 2), 0);
  EXPECT_EQ(r.at(1, 0, 2), 255);
  const ImageU8 a = load_color(p, true);
  EXPECT_EQ(a.c, 4);
  EXPECT_EQ(a.at(0, 0, 3), 255);
}

TEST(ImageIo, EightBitDepthRefused) {
  const fs::path p = test::temp_dir() / "d.png";
  save_png(p, ImageU8(4, 4, 1, 9));
  try {
    load_depth(p, std::nullopt);
    FAIL() << "8-bit depth accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("8-bit"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("d.png"), std::string::npos) << e.what();
  }
}

TEST(ImageIo, MultiChannelDepthRefused) {
  const fs::path p = test::temp_dir() / "d.exr";
  save_exr(p, ImageF(4, 4, 3, 1.0f));
  EXPECT_THROW(load_depth(p, std::nullopt, 1), Error);
}

TEST(ImageIo, TruncatedAndEmptyFilesRefused) {
  const fs::path dir = test::temp_dir();
  save_png(dir / "c.png", ImageU8(64, 64, 3, 77));
  const std::string bytes = read_file(dir / "c.png");
  std::ofstream(dir / "t.png", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  std::ofstream(dir / "z.png", std::ios::binary);
  EXPECT_THROW(load_color(dir / "t.png"), Error);
  EXPECT_THROW(load_color(dir / "z.png"), Error);
  EXPECT_THROW(load_color(dir / "missing.png"), Error);
}

TEST(ImageIo, AbsurdHeaderDimensionsRefusedBeforeDecoding) {
  const fs::path dir = test::temp_dir();
  save_png(dir / "c.png", ImageU8(8, 8, 3, 77));
  std::string bytes = read_file(dir / "c.png");
  // IHDR width/height at offsets 16 and 20: claim 60000 x 60000.
  for (int off : {16, 20}) {
    bytes[off] = 0;
    bytes[off + 1] = 0;
    bytes[off + 2] = static_cast<char>(0xEA);
    bytes[off + 3] = 0x60;
  }
  std::ofstream(dir / "big.png", std::ios::binary) << bytes;
  try {
    load_color(dir / "big.png");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("60000x60000"), std::string::npos) << e.what();
  }
}

// An error about a file being written names the output the user will look for, not the staging
// folder (removed by the time the message is printed); a longer name that merely starts with the
// staging path is left alone.
TEST(AtomicFile, ErrorsNameTheOutputNotItsStagingFolder) {
  const fs::path dir = test::temp_dir();
  std::string inside, longer, after;
  {
    AtomicDir d(dir / "out");
    inside = Error(d.path().string() + "/depth/a.exr: write failed").what();
    longer = Error(d.path().string() + "7/a.exr").what();
    after = d.path().string();
  }
  EXPECT_EQ(inside, (dir / "out").string() + "/depth/a.exr: write failed");
  EXPECT_EQ(longer, after + "7/a.exr");
  EXPECT_EQ(std::string(Error(after + "/a.exr").what()), after + "/a.exr");  // no longer staged
}

TEST(AtomicFile, DirCommitReplacesAndAbortRemoves) {
  const fs::path dir = test::temp_dir();
  {
    AtomicDir d(dir / "out");
    write_file_atomic(d.path() / "a.txt", "1");
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
  {
    AtomicDir d(dir / "out");
    write_file_atomic(d.path() / "a.txt", "2");
    d.commit();
  }
  EXPECT_EQ(read_file(dir / "out" / "a.txt"), "2");
  std::vector<fs::path> leftovers;
  for (auto& e : fs::directory_iterator(dir)) leftovers.push_back(e.path());
  EXPECT_EQ(leftovers.size(), 1u);
}
