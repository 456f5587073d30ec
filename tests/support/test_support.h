#pragma once
// Shared by texel's tests: a temporary folder per test, running the CLI, small synthetic scans.
#include <filesystem>
#include <string>

#include "texel/core/error.h"
#include "texel/model/texel_image.h"

namespace texel::test {

// Runs fn and returns the texel::Error message (empty when nothing was thrown).
template <typename F>
std::string error_of(F&& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// A fresh, empty folder for the running test (removed and recreated on each call with a new tag).
std::filesystem::path temp_dir(const std::string& tag = "");

// Bundled sample data (tests/data).
inline std::filesystem::path data_dir() { return TEXEL_TEST_DATA; }

struct CmdResult {
  int code = -1;
  std::string out, err;
};
// Runs the texel CLI with the given argument string (shell-quoted by the caller).
CmdResult run_cli(const std::string& args);

// A pinhole scan looking down -z at a function z(x_n, y_n), colour from a checkerboard.
struct PlaneSpec {
  int w = 64, h = 48;
  double f = 60;              // focal length of the depth and colour grids (pixels)
  double distance = 2.0;      // z-depth of the plane
  DepthType type = DepthType::Z;
};
TexelImage make_plane_scan(const PlaneSpec& spec);

// Writes a minimal native dataset with the given scans; returns its folder.
std::filesystem::path write_dataset(const TexelModel& model, const std::filesystem::path& dir);

std::string shell_quote(const std::string& s);

}  // namespace texel::test
