#pragma once
// Sensor poses for the synthesiser: a ring (orbit) or random positions on a spherical cap around
// a look-at point, or poses from a file; test views are placed between neighbouring scans, never
// on one. Positions scale with the scene through its ViewHint.
#include <filesystem>
#include <optional>
#include <vector>

#include "texel/core/types.h"
#include "texel/synth/scene.h"

namespace texel::synth {

enum class PoseKind { Ring, Cap, File };

struct PoseOptions {
  PoseKind kind = PoseKind::Ring;
  std::filesystem::path file;             // PoseKind::File: JSON with frames[].transform_matrix
  std::optional<double> radius_min;       // ring: horizontal distance from look_at; cap: distance
  std::optional<double> radius_max;       //   (default: the scene's hint)
  std::optional<double> height;           // ring: camera height above look_at (default: hint)
  std::optional<Vec3d> look_at;           // default: the scene's hint
};

struct PoseSet {
  std::vector<Mat4d> scans;  // camera-to-world, OpenGL camera axes
  std::vector<Mat4d> tests;
};

// Camera-to-world of a camera at `eye` looking at `target`, `up` roughly the image's +y (OpenGL
// axes: -z forward); the one look-at of texel, tests included.
Mat4d look_at(const Vec3d& eye, const Vec3d& target, const Vec3d& up = Vec3d::UnitY());

// `scans` scan poses and `tests` test views. Cap positions are drawn from `seed`; a pose file
// fixes the number of scans (its frame count).
PoseSet make_poses(const PoseOptions& opts, const ViewHint& hint, int scans, int tests, uint64_t seed);

// Reads a pose file: {"frames": [{"transform_matrix": 4x4 rows}, ...]} (any transforms.json).
std::vector<Mat4d> read_pose_file(const std::filesystem::path& file);

// A pose moved by exactly `deg` degrees about a random axis through the camera centre and `m`
// metres in a random direction (registration error).
Mat4d perturb_pose(const Mat4d& pose, double deg, double m, uint64_t seed);

}  // namespace texel::synth
