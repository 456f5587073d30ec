#pragma once
// Fixtures for the importer tests: small copies of the bundled samples and a TUM RGB-D folder
// built from 7-Scenes frames (no TUM sequence is bundled).
#include <filesystem>
#include <string>
#include <vector>

#include "support/test_support.h"
#include "texel/model/texel_image.h"

namespace texel::test {

inline std::filesystem::path redwood_dir() { return data_dir() / "open3d-icl-livingroom-5"; }
inline std::filesystem::path sevenscenes_dir() { return data_dir() / "7scenes-redkitchen-20"; }
inline std::filesystem::path stanford_dir() { return data_dir() / "stanford-bunny-range"; }
inline std::filesystem::path kitti_dir() { return data_dir() / "kitti-object-000000"; }

// Copies a sample folder (recursively) to `to`, so a test may break or prune it.
void copy_sample(const std::filesystem::path& from, const std::filesystem::path& to);

// A 7-Scenes folder holding only the given frame ids (e.g. "frame-000200").
std::filesystem::path sevenscenes_subset(const std::filesystem::path& to, const std::vector<std::string>& ids);

struct TumFixture {
  std::filesystem::path dir;
  std::vector<std::string> ids;  // the 7-Scenes frames it holds, in order
};
// The given 7-Scenes frames written in TUM layout: rgb/ + depth/ (16-bit, 5000 units per metre),
// rgb.txt and depth.txt with depth stamps 8 ms after colour, groundtruth.txt with the pose 4 ms
// after each colour stamp (quaternions) and decoys farther away; plus one colour image without a
// depth within 0.02 s and one pair without ground truth, which the importer must drop.
// with_camera: write camera.txt with the 7-Scenes K.
TumFixture make_tum_fixture(const std::filesystem::path& to, const std::vector<std::string>& ids, bool with_camera = true);

}  // namespace texel::test
