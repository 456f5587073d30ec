#pragma once
// Importers of source dataset layouts (issue 2). Each converts the source's conventions to
// texel's (FORMAT.md): pixel centres at u + 0.5, OpenGL camera axes, metres; the source's world
// frame is kept as it is; scan names are the source's frame ids. The conventions each one
// assumes are written down in tests/data/<sample>/SOURCE.md.
#include <filesystem>

#include "texel/io/dataset.h"

namespace texel {

// Redwood / Open3D: color/ + depth/ folders, a *.log camera-to-world trajectory, an Open3D
// PinholeCameraIntrinsic JSON (optional: PrimeSense default).
bool detect_redwood(const std::filesystem::path& dir);
TexelModel load_redwood(const std::filesystem::path& dir, const LoadOptions& opts);

// Microsoft 7-Scenes: frame-NNNNNN.{color.png|color.jpg, depth.png, pose.txt} (+ camera-intrinsics.txt).
bool detect_7scenes(const std::filesystem::path& dir);
TexelModel load_7scenes(const std::filesystem::path& dir, const LoadOptions& opts);

// TUM RGB-D: rgb.txt, depth.txt, groundtruth.txt (+ optional camera.txt: "fx fy cx cy [k1 k2 p1 p2 k3]").
bool detect_tum(const std::filesystem::path& dir);
TexelModel load_tum(const std::filesystem::path& dir, const LoadOptions& opts);

// Stanford 3D Scanning Repository range scans: ASCII PLY with a range_grid + a .conf of poses.
bool detect_stanford(const std::filesystem::path& dir);
TexelModel load_stanford(const std::filesystem::path& dir, const LoadOptions& opts);
// When no importer recognised `dir`: a .conf there that is not a Stanford one is named, with
// what is wrong with it (throws); returns when there is none.
void explain_stanford(const std::filesystem::path& dir);

// KITTI object benchmark: velodyne/*.bin + image_2/*.png + calib/*.txt, one scan per frame.
bool detect_kitti(const std::filesystem::path& dir);
TexelModel load_kitti(const std::filesystem::path& dir, const LoadOptions& opts);

}  // namespace texel
