#pragma once
// `texel synth`: renders a scene from simulated texel-camera poses and writes a native dataset
// (FORMAT.md) with ground-truth test views (DESIGN.md §7).
//   transforms.json       scans: images/scan_NNN.png (RGB8) + depth/scan_NNN.exr (or 16-bit .png)
//   transforms_test.json  ground truth: images_test/test_NNN.png (RGBA8, alpha = coverage)
//                         + depth_test/test_NNN.exr (z-depth, metres, 0 = nothing)
//   true_poses.json       {"frames": [{file_path, transform_matrix_true, transform_matrix_written}]}
// The same options and seed give the same bytes in every file.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "texel/core/camera.h"
#include "texel/gpu/context.h"
#include "texel/synth/poses.h"
#include "texel/synth/sensor.h"

namespace texel::synth {

enum class DepthFormat { Exr, Png16 };

struct SynthOptions {
  std::filesystem::path scene;       // glTF / GLB / OBJ file or folder; empty = built-in room corner
  uint64_t seed = 1;                 // drives noise, dropout, cap poses and pose error
  int scans = 6;                     // number of texel images
  int test_views = 3;                // ground-truth views between the scans
  int color_w = 320, color_h = 240;  // EO camera image size
  int test_w = 0, test_h = 0;        // ground-truth view size (0 = the EO camera's), same vertical field of view
  double fov_x_deg = 60;             // EO camera horizontal field of view
  Distortion distortion;             // EO lens (scans and test views; the ladar stays pinhole)
  int supersample = 3;               // EO anti-aliasing: supersample^2 samples per pixel
  int depth_w = 160, depth_h = 120;  // ladar grid (co-axial with the camera, same field of view)
  DepthType depth_type = DepthType::Range;  // what the depth files hold: range (ladar) or z
  DepthFormat depth_format = DepthFormat::Exr;  // float EXR (metres) or 16-bit PNG (depth_unit)
  double depth_unit = 0.001;         // metres per 16-bit PNG unit (synthesize refuses one that cannot hold
                                     // a scan's depth faithfully: beyond 65534 units, or rounding error
                                     // unit/sqrt(12) above both the noise and 0.1 % at the nearest return)
  LadarOptions ladar;                // noise, beam, dropout, maximum range
  double pose_error_deg = 0;         // registration error written into transforms.json: rotation
  double pose_error_m = 0;           //   and translation of each written pose (true in true_poses)
  std::vector<int> pose_error_scans; // the scans that get it; empty = every scan but scan 0, which
                                     //   stays exact so that a model registered with scan 0 fixed
                                     //   (`texel register`'s default) lands in the truth's frame
  bool pose_error_all = false;       // every scan, scan 0 too (overrides pose_error_scans)
  PoseOptions poses;                 // ring (default), cap, or a pose file

  // Throws texel::Error with a one-line message on a bad value.
  void Check() const;
  // The EO camera's intrinsics (square pixels, centred principal point, the lens's distortion).
  Intrinsics color_intrinsics() const;
  // The ladar's: the colour intrinsics scaled to the depth grid (co-axial, FORMAT.md); through a
  // lens, the pinhole canvas that covers the lens's field scaled to it (pixels then slightly
  // non-square).
  Intrinsics depth_intrinsics() const;
  // The ground-truth views': the colour intrinsics scaled to the test size.
  Intrinsics test_intrinsics() const;
};

// Loads the scene (or builds the built-in one), renders every scan and test view and writes the
// dataset to `out` atomically (temporary folder renamed into place). Uses `ctx` when given
// (it must be current), else creates a headless context for the call.
void synthesize(const SynthOptions& opts, const std::filesystem::path& out, gpu::Context* ctx = nullptr);

// The same with a scene already in memory (tests, demos); opts.scene is only recorded.
void synthesize(const Scene& scene, const SynthOptions& opts, const std::filesystem::path& out,
                gpu::Context* ctx = nullptr);

}  // namespace texel::synth
