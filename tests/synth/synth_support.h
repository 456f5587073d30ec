#pragma once
// Shared by the synth tests: small scenes with known geometry and a pose file writer.
#include <filesystem>
#include <vector>

#include "texel/synth/mesh_builder.h"
#include "texel/synth/synthesize.h"

namespace texel::test {

// One untextured material; quads added with synth::add_quad.
inline synth::Scene flat_scene() {
  synth::Scene s;
  s.name = "test";
  s.materials.emplace_back();
  s.materials.back().base_color = Eigen::Vector4f(0.5f, 0.5f, 0.5f, 1.0f);
  return s;
}

// A square of side `size` in the plane z = -distance (facing a camera at the origin).
inline void add_wall(synth::Scene& s, double distance, double size, double x0 = 0, double x1 = 0) {
  if (x1 <= x0) {
    x0 = -size / 2;
    x1 = size / 2;
  }
  synth::add_quad(s, Vec3d(x0, -size / 2, -distance), Vec3d(x1 - x0, 0, 0), Vec3d(0, size, 0), 1.0, 0);
}

// A pose file holding the given camera-to-world matrices.
std::filesystem::path write_pose_file(const std::filesystem::path& dir, const std::vector<Mat4d>& poses);

// Small, fast options: few scans, small images, no noise unless asked.
synth::SynthOptions small_options();

}  // namespace texel::test
