#include "bad_input_fixture.h"

#include <algorithm>
#include <cctype>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"

namespace fs = std::filesystem;

namespace texel::test {

void BadInput::SetUp() {
  TexelModel m;
  PlaneSpec spec;
  spec.w = 16;
  spec.h = 12;
  spec.f = 15;
  TexelImage a = make_plane_scan(spec);
  a.name = "a";
  spec.distance = 2.5;
  TexelImage b = make_plane_scan(spec);
  b.name = "b";
  b.world_from_color(0, 3) = 0.5;
  m.scans.push_back(std::move(a));
  m.scans.push_back(std::move(b));
  m.finalize();
  dir_ = temp_dir() / "ds";
  write_native_dataset(m, dir_);
  j_ = nlohmann::json::parse(read("transforms.json"));
}

void BadInput::write_json() const { write_text("transforms.json", j_.dump(2)); }

void BadInput::write_text(const std::string& rel, const std::string& text) const {
  std::ofstream f(dir_ / rel, std::ios::binary | std::ios::trunc);
  f << text;
  ASSERT_TRUE(f.good()) << rel;
}

std::string BadInput::read(const std::string& rel) const { return read_file(dir_ / rel); }

CmdResult BadInput::info(const std::string& flags) const {
  return run_cli("info " + flags + (flags.empty() ? "" : " ") + shell_quote(dir_.string()));
}

static std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

void expect_refused(const CmdResult& r, const std::string& file, std::initializer_list<const char*> words) {
  EXPECT_EQ(r.code, 1) << "stderr: " << r.err;
  const auto lines = std::count(r.err.begin(), r.err.end(), '\n');
  EXPECT_GE(lines, 1) << r.err;
  EXPECT_LE(lines, 3) << r.err;
  EXPECT_NE(r.err.find(file), std::string::npos) << "stderr does not name " << file << ": " << r.err;
  const std::string err = lower(r.err);
  bool found = false;
  for (const char* w : words) found = found || err.find(lower(w)) != std::string::npos;
  std::string list;
  for (const char* w : words) list += std::string(" '") + w + "'";
  EXPECT_TRUE(found) << "stderr has none of" << list << ": " << r.err;
}

std::string encode_with_opencv(const std::string& ext, int w, int h, int cv_type, double value) {
  cv::Mat m(h, w, cv_type, cv::Scalar::all(value));
  std::vector<uchar> buf;
  EXPECT_TRUE(cv::imencode(ext, m, buf)) << ext;
  return {reinterpret_cast<const char*>(buf.data()), buf.size()};
}

}  // namespace texel::test
