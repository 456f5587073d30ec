#include "support/test_support.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "texel/io/dataset.h"

namespace fs = std::filesystem;

namespace texel::test {

fs::path temp_dir(const std::string& tag) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "texel";
  for (char& c : name)
    if (c == '/') c = '_';
  fs::path p = fs::temp_directory_path() / ("texel-tests-" + std::to_string(getuid())) /
               (name + (tag.empty() ? "" : "-" + tag) + "-" + std::to_string(getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

static std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

CmdResult run_cli(const std::string& args) {
  const fs::path dir = fs::temp_directory_path() / ("texel-cli-" + std::to_string(getpid()));
  fs::create_directories(dir);
  static int counter = 0;
  const fs::path out = dir / ("out" + std::to_string(counter) + ".txt");
  const fs::path err = dir / ("err" + std::to_string(counter++) + ".txt");
  const std::string cmd = std::string(TEXEL_CLI) + " " + args + " >" + out.string() + " 2>" + err.string() + " </dev/null";
  const int status = std::system(cmd.c_str());
  CmdResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  fs::remove(out);
  fs::remove(err);
  std::error_code ec;
  fs::remove(dir, ec);  // only when empty: another call of this process may still be writing there
  return r;
}

TexelImage make_plane_scan(const PlaneSpec& spec) {
  TexelImage s;
  s.name = "plane";
  Intrinsics k;
  k.fx = k.fy = spec.f;
  k.cx = spec.w / 2.0;
  k.cy = spec.h / 2.0;
  k.w = spec.w;
  k.h = spec.h;
  s.color_intrinsics = k;
  s.color = ImageU8(spec.w, spec.h, 3);
  for (int y = 0; y < spec.h; ++y)
    for (int x = 0; x < spec.w; ++x)
      for (int c = 0; c < 3; ++c) s.color.at(x, y, c) = ((x / 4 + y / 4) % 2) ? 220 : 30;
  ImageF depth(spec.w, spec.h, 1);
  for (int v = 0; v < spec.h; ++v)
    for (int u = 0; u < spec.w; ++u)
      depth.at(u, v) = static_cast<float>(spec.type == DepthType::Z ? spec.distance : z_to_range(k, u, v, spec.distance));
  fill_pinhole_scan(s, depth, spec.type, k);
  return s;
}

fs::path write_dataset(const TexelModel& model, const fs::path& dir) {
  write_native_dataset(model, dir);
  return dir;
}

}  // namespace texel::test
