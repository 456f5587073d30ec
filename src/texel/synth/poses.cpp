#include "texel/synth/poses.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "texel/core/camera.h"
#include "texel/core/error.h"
#include "texel/io/atomic_file.h"
#include "texel/io/json_parse.h"
#include "texel/synth/rng.h"

namespace fs = std::filesystem;

namespace texel::synth {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;

// A camera on an orbit about the look-at point: azimuth about +Y (0 = +X, pi/2 = +Z),
// horizontal distance and height above the target.
struct Orbit {
  double az = 0, horiz = 1, height = 0;
};

Mat4d orbit_pose(const Orbit& o, const Vec3d& target) {
  return look_at(target + Vec3d(o.horiz * std::cos(o.az), o.height, o.horiz * std::sin(o.az)), target);
}

Orbit lerp(const Orbit& a, const Orbit& b, double f) {
  return {a.az + (b.az - a.az) * f, a.horiz + (b.horiz - a.horiz) * f, a.height + (b.height - a.height) * f};
}

Mat4d lerp(const Mat4d& a, const Mat4d& b, double f) {
  const Eigen::Quaterniond qa(Mat3d(a.block<3, 3>(0, 0))), qb(Mat3d(b.block<3, 3>(0, 0)));
  Mat4d m = Mat4d::Identity();
  m.block<3, 3>(0, 0) = qa.slerp(f, qb).toRotationMatrix();
  m.block<3, 1>(0, 3) = (1 - f) * a.block<3, 1>(0, 3) + f * b.block<3, 1>(0, 3);
  return m;
}

// Where test view j of T goes among L intervals between neighbouring scans: (interval,
// fraction), the fraction strictly inside (0, 1) so a test view never sits on a scan.
std::pair<int, double> test_slot(int j, int tests, int intervals) {
  if (tests <= intervals) return {static_cast<int>((j + 0.5) * intervals / tests), 0.5};
  const int per = (tests + intervals - 1) / intervals;
  return {j % intervals, (j / intervals + 1.0) / (per + 1.0)};
}

// Test views between orbit scans (in azimuth order; a full ring wraps around).
std::vector<Mat4d> tests_between(std::vector<Orbit> scans, int tests, bool full_ring, const Vec3d& target) {
  std::vector<Mat4d> out;
  if (tests <= 0) return out;
  if (scans.size() == 1) {
    // One scan: the test views turn away from it in azimuth.
    for (int j = 0; j < tests; ++j) {
      Orbit o = scans[0];
      o.az += (j + 1) * 10 * kDeg * (j % 2 ? -1 : 1);
      out.push_back(orbit_pose(o, target));
    }
    return out;
  }
  if (full_ring) {
    Orbit wrap = scans.front();
    wrap.az += 2 * kPi;
    scans.push_back(wrap);
  }
  const int intervals = static_cast<int>(scans.size()) - 1;
  for (int j = 0; j < tests; ++j) {
    const auto [i, f] = test_slot(j, tests, intervals);
    out.push_back(orbit_pose(lerp(scans[static_cast<size_t>(i)], scans[static_cast<size_t>(i) + 1], f), target));
  }
  return out;
}

}  // namespace

Mat4d look_at(const Vec3d& eye, const Vec3d& target, const Vec3d& up_hint) {
  const Vec3d back = (eye - target).normalized();  // camera +z points away from what it sees
  Vec3d up = up_hint.normalized();
  if (back.cross(up).norm() < 1e-6)  // looking along `up`: any other axis will do
    up = std::abs(back.z()) < 0.9 ? Vec3d(-Vec3d::UnitZ()) : Vec3d(Vec3d::UnitY());
  const Vec3d right = up.cross(back).normalized();
  const Vec3d cam_up = back.cross(right);
  Mat4d m = Mat4d::Identity();
  m.block<3, 1>(0, 0) = right;
  m.block<3, 1>(0, 1) = cam_up;
  m.block<3, 1>(0, 2) = back;
  m.block<3, 1>(0, 3) = eye;
  return m;
}

PoseSet make_poses(const PoseOptions& opts, const ViewHint& hint, int scans, int tests, uint64_t seed) {
  PoseSet set;
  const Vec3d target = opts.look_at.value_or(hint.target);
  const double height = opts.height.value_or(hint.height);
  const double az_min = hint.az_min_deg * kDeg, span = (hint.az_max_deg - hint.az_min_deg) * kDeg;
  const bool full = hint.full_ring();

  if (opts.kind == PoseKind::File) {
    set.scans = read_pose_file(opts.file);
    const int n = static_cast<int>(set.scans.size());
    for (int j = 0; j < tests; ++j) {
      if (n == 1) {
        Mat4d m = set.scans[0];
        m.block<3, 3>(0, 0) = Eigen::AngleAxisd((j + 1) * 5 * kDeg, Vec3d::UnitY()).toRotationMatrix() * m.block<3, 3>(0, 0);
        set.tests.push_back(m);
        continue;
      }
      const auto [i, f] = test_slot(j, tests, n - 1);
      set.tests.push_back(lerp(set.scans[static_cast<size_t>(i)], set.scans[static_cast<size_t>(i) + 1], f));
    }
    return set;
  }

  std::vector<Orbit> orbits;
  if (opts.kind == PoseKind::Ring) {
    const double rmin = opts.radius_min.value_or(hint.radius_min), rmax = opts.radius_max.value_or(opts.radius_min ? rmin : hint.radius_max);
    for (int k = 0; k < scans; ++k) {
      Orbit o;
      o.az = full ? az_min + 2 * kPi * k / scans : az_min + span * (k + 0.5) / scans;
      // Radii spread over the range by the golden ratio, so neighbours see at different scales.
      const double t = std::fmod(0.5 + 0.6180339887498949 * k, 1.0);
      o.horiz = rmin + (rmax - rmin) * t;
      o.height = height;
      orbits.push_back(o);
    }
  } else {
    // Cap: directions uniform in area between the hint's polar angles, distances uniform.
    const double dmin = opts.radius_min.value_or(std::hypot(hint.radius_min, hint.height));
    const double dmax = opts.radius_max.value_or(opts.radius_min ? dmin : std::hypot(hint.radius_max, hint.height));
    const double c0 = std::cos(hint.polar_min_deg * kDeg), c1 = std::cos(hint.polar_max_deg * kDeg);
    Rng rng(derive_seed(seed, 0x706f736573ull));
    for (int k = 0; k < scans; ++k) {
      const double az = full ? rng.uniform(0, 2 * kPi) + az_min : az_min + span * rng.uniform();
      const double polar = std::acos(rng.uniform(c1, c0));
      const double d = rng.uniform(dmin, dmax);
      orbits.push_back({az, d * std::sin(polar), d * std::cos(polar)});
    }
    std::sort(orbits.begin(), orbits.end(), [](const Orbit& a, const Orbit& b) { return a.az < b.az; });
  }
  for (const Orbit& o : orbits) set.scans.push_back(orbit_pose(o, target));
  set.tests = tests_between(orbits, tests, full, target);
  return set;
}

std::vector<Mat4d> read_pose_file(const fs::path& file) {
  nlohmann::json j = parse_json_text(read_file(file, size_t(64) << 20), file);
  if (!j.is_object() || !j.contains("frames") || !j["frames"].is_array() || j["frames"].empty())
    fail(file, "pose file needs a non-empty 'frames' array");
  // The same bound as --scans: each frame becomes a rendered scan.
  if (j["frames"].size() > 10000) failf(file, "pose file has {} frames; at most 10000 scans are synthesised", j["frames"].size());
  std::vector<Mat4d> poses;
  for (size_t i = 0; i < j["frames"].size(); ++i) {
    const auto& f = j["frames"][i];
    const auto bad = [&] { failf(file, "frame {}: 'transform_matrix' must be a rigid 4x4 array of rows", i); };
    if (!f.is_object()) failf(file, "frame {}: must be an object holding 'transform_matrix'", i);
    if (!f.contains("transform_matrix"))
      failf(file, "frame {}: missing 'transform_matrix'{}", i,
            f.contains("transform_matrix_true") ? " (a true_poses.json holds 'transform_matrix_true': use the dataset's transforms.json)" : "");
    const auto& t = f["transform_matrix"];
    if (!t.is_array() || t.size() != 4) bad();
    Mat4d m;
    for (int r = 0; r < 4; ++r) {
      if (!t[r].is_array() || t[r].size() != 4) bad();
      for (int c = 0; c < 4; ++c) {
        if (!t[r][c].is_number()) bad();
        m(r, c) = t[r][c].get<double>();
      }
    }
    if (!is_rigid(m, 1e-4)) bad();
    poses.push_back(m);
  }
  return poses;
}

Mat4d perturb_pose(const Mat4d& pose, double deg, double m, uint64_t seed) {
  Rng rng(seed);
  auto direction = [&] {
    Vec3d d;
    do d = Vec3d(rng.normal(), rng.normal(), rng.normal());
    while (d.norm() < 1e-9);
    return Vec3d(d.normalized());
  };
  const Vec3d axis = direction(), shift = direction();
  Mat4d out = pose;
  out.block<3, 3>(0, 0) = pose.block<3, 3>(0, 0) * Eigen::AngleAxisd(deg * kDeg, axis).toRotationMatrix();
  out.block<3, 1>(0, 3) += m * shift;
  return out;
}

}  // namespace texel::synth
