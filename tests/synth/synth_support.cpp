#include "synth/synth_support.h"

#include <nlohmann/json.hpp>

#include "texel/io/atomic_file.h"

namespace texel::test {

std::filesystem::path write_pose_file(const std::filesystem::path& dir, const std::vector<Mat4d>& poses) {
  nlohmann::json j = {{"frames", nlohmann::json::array()}};
  for (const Mat4d& m : poses) {
    nlohmann::json rows = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
    j["frames"].push_back({{"transform_matrix", rows}});
  }
  const auto p = dir / "poses.json";
  write_file_atomic(p, j.dump());
  return p;
}

synth::SynthOptions small_options() {
  synth::SynthOptions o;
  o.scans = 2;
  o.test_views = 1;
  o.color_w = 64;
  o.color_h = 48;
  o.depth_w = 32;
  o.depth_h = 24;
  o.supersample = 2;
  return o;
}

}  // namespace texel::test
