// Imported poses are proven by geometry, not by reading back what was written: overlapping
// frames' back-projected depth must agree in the world frame, and each test also shows that the
// wrong convention (camera-to-world read as world-to-camera, bun.conf's rotation untransposed)
// fails the same check.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "io/importer_fixtures.h"
#include "support/test_support.h"
#include "texel/io/dataset.h"

using namespace texel;
namespace fs = std::filesystem;

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::infinity();
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Frame A's points (every `step`-th pixel) reprojected into pinhole frame B: the distance from
// each to B's back-projected point at the pixel it lands on. Returns the median (metres).
double reprojection_median(const TexelImage& a, const Mat4d& world_from_a, const TexelImage& b, const Mat4d& world_from_b,
                           int step = 4, size_t* count = nullptr) {
  const Mat4d b_from_world = world_from_b.inverse();
  std::vector<double> d;
  for (int v = 0; v < a.grid.h; v += step)
    for (int u = 0; u < a.grid.w; u += step) {
      if (!a.valid(u, v)) continue;
      const Vec3d pw = (world_from_a * a.point_sensor(u, v).homogeneous()).head<3>();
      const Vec3d pb = (b_from_world * pw.homogeneous()).head<3>();
      const auto px = b.grid.pinhole.project(pb);
      if (!px) continue;
      const int ub = static_cast<int>(std::floor(px->x())), vb = static_cast<int>(std::floor(px->y()));
      if (ub < 0 || vb < 0 || ub >= b.grid.w || vb >= b.grid.h || !b.valid(ub, vb)) continue;
      const Vec3d qw = (world_from_b * b.point_sensor(ub, vb).homogeneous()).head<3>();
      d.push_back((qw - pw).norm());
    }
  if (count) *count = d.size();
  return median(d);
}

// The same pose read the other way round: an OpenCV camera-to-world matrix taken as world-to-camera.
Mat4d as_world_to_camera(const Mat4d& world_from_color) {
  const Mat4d cv = world_from_color * opencv_to_opengl();
  return Mat4d(cv.inverse()) * opencv_to_opengl();
}

// The wrong reading's error grows with the baseline between the two frames (for a pure
// translation it only turns the translation's direction), so between frames a few centimetres
// apart it cannot miss by much: Redwood's neighbours are 2.3 cm apart and it misses by 17 mm
// there, but by 140 mm from the first frame to the last (9.8 cm). So each pair must show it
// clearly worse than the right reading, and the widest pair (first to last) far beyond the limit.
void expect_overlapping_frames_agree(const TexelModel& m, double limit) {
  auto wrong_median = [](const TexelImage& a, const TexelImage& b) {
    return reprojection_median(a, as_world_to_camera(a.world_from_color), b, as_world_to_camera(b.world_from_color));
  };
  for (size_t i = 0; i + 1 < m.scans.size(); ++i) {
    const TexelImage &a = m.scans[i], &b = m.scans[i + 1];
    size_t n = 0;
    const double med = reprojection_median(a, a.world_from_sensor(), b, b.world_from_sensor(), 4, &n);
    EXPECT_LT(med, limit) << a.name << " -> " << b.name;
    EXPECT_GT(n, 5000u) << a.name << " -> " << b.name << ": too little overlap";
    const double wrong = wrong_median(a, b);
    EXPECT_GT(wrong, 2.5 * med) << a.name << " -> " << b.name << ": the inverted pose should not agree";
    std::printf("[ geometry ] %s -> %s: median %.1f mm over %zu points (as world-to-camera: %.1f mm)\n", a.name.c_str(),
                b.name.c_str(), med * 1e3, n, wrong * 1e3);
  }
  ASSERT_GE(m.scans.size(), 2u);
  const TexelImage &first = m.scans.front(), &last = m.scans.back();
  const double wrong = wrong_median(first, last);
  EXPECT_GT(wrong, 1.5 * limit) << first.name << " -> " << last.name << ": the inverted pose should not agree";
  std::printf("[ geometry ] %s -> %s (widest pair) as world-to-camera: %.1f mm\n", first.name.c_str(), last.name.c_str(),
              wrong * 1e3);
}

// Nearest-neighbour distances from points to a cloud, by a uniform grid hash of `cell` metres
// (searching the 27 cells around each point, so distances up to `cell` are exact).
class PointHash {
 public:
  PointHash(const std::vector<Vec3d>& pts, double cell) : pts_(pts), cell_(cell) {
    for (size_t i = 0; i < pts_.size(); ++i) cells_[key(pts_[i])].push_back(i);
  }
  double nearest(const Vec3d& p) const {
    double best = std::numeric_limits<double>::infinity();
    const Eigen::Vector3i c = (p / cell_).array().floor().cast<int>();
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = cells_.find(pack(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (size_t i : it->second) best = std::min(best, (pts_[i] - p).norm());
        }
    return best;
  }

 private:
  static int64_t pack(const Eigen::Vector3i& c) {
    return (int64_t(c.x() & 0x1fffff) << 42) | (int64_t(c.y() & 0x1fffff) << 21) | int64_t(c.z() & 0x1fffff);
  }
  int64_t key(const Vec3d& p) const { return pack((p / cell_).array().floor().cast<int>()); }
  std::vector<Vec3d> pts_;
  double cell_;
  std::unordered_map<int64_t, std::vector<size_t>> cells_;
};

std::vector<Vec3d> world_points(const TexelImage& s, int step) {
  std::vector<Vec3d> out;
  size_t k = 0;
  for (int v = 0; v < s.grid.h; ++v)
    for (int u = 0; u < s.grid.w; ++u)
      if (s.valid(u, v) && k++ % static_cast<size_t>(step) == 0) out.push_back(s.point_world(u, v));
  return out;
}

struct Overlap {
  double median_mm, fraction;
};
// Median NN distance of the points that overlap the reference (NN within 5 mm), and their share.
Overlap overlap(const PointHash& ref, const std::vector<Vec3d>& pts) {
  std::vector<double> d;
  for (const Vec3d& p : pts) {
    const double n = ref.nearest(p);
    if (n < 0.005) d.push_back(n);
  }
  return {median(d) * 1e3, double(d.size()) / pts.size()};
}

}  // namespace

TEST(PoseGeometry, SevenScenesOverlappingFramesAgree) {
  const fs::path dir = test::sevenscenes_subset(
      test::temp_dir() / "7s", {"frame-000200", "frame-000210", "frame-000300", "frame-000310", "frame-000380", "frame-000390"});
  const TexelModel m = load_dataset(dir);
  ASSERT_EQ(m.scans.size(), 6u);
  // Neighbours (7 cm apart) agree within 5-11 mm; 210 -> 300 and 310 -> 380 are 0.6 m apart and
  // agree within 22 and 13 mm. No reading of the data does better for 210 -> 300 (depth focal
  // length 565-605: at best 21.3 mm at 590-595; depth scale 0.98-1.02: 20.6 mm at 0.98; principal
  // point +-0.5 px and the file's unorthonormalised rotations: no change), so it is the
  // KinectFusion poses' drift and the Kinect's noise at 2-3 m, and the limit here is 25 mm.
  expect_overlapping_frames_agree(m, 0.025);
}

TEST(PoseGeometry, RedwoodTrajectoryFramesAgree) {
  const TexelModel m = load_dataset(test::redwood_dir());
  expect_overlapping_frames_agree(m, 0.02);
}

TEST(PoseGeometry, TumFixtureFramesAgree) {
  const auto fx = test::make_tum_fixture(test::temp_dir() / "tum", {"frame-000300", "frame-000310"});
  expect_overlapping_frames_agree(load_dataset(fx.dir), 0.02);
}

TEST(PoseGeometry, StanfordScansAlignBelowOneMillimetre) {
  const TexelModel m = load_dataset(test::stanford_dir());
  ASSERT_EQ(m.scans.size(), 3u);
  const PointHash ref(world_points(m.scans[0], 1), 0.005);

  // bun.conf's own numbers, for the wrong reading X_world = R(q) X_scan + t.
  std::ifstream conf(test::stanford_dir() / "bun.conf");
  std::map<std::string, std::pair<Vec3d, Eigen::Quaterniond>> poses;
  for (std::string line; std::getline(conf, line);) {
    std::istringstream ss(line);
    std::string kw, file;
    double t[3], q[4];
    if (ss >> kw >> file >> t[0] >> t[1] >> t[2] >> q[0] >> q[1] >> q[2] >> q[3] && kw == "bmesh")
      poses[fs::path(file).stem().string()] = {Vec3d(t[0], t[1], t[2]), Eigen::Quaterniond(q[3], q[0], q[1], q[2])};
  }
  for (size_t i = 1; i < m.scans.size(); ++i) {
    const std::vector<Vec3d> pts = world_points(m.scans[i], 4);
    const Overlap ok = overlap(ref, pts);
    EXPECT_LT(ok.median_mm, 1.0) << m.scans[i].name;
    EXPECT_GT(ok.fraction, 0.3) << m.scans[i].name;
    // Undo the importer's R^T and apply R instead.
    const auto& [t, q] = poses.at(m.scans[i].name);
    const Mat3d r = q.normalized().toRotationMatrix();
    std::vector<Vec3d> wrong;
    for (const Vec3d& p : pts) wrong.push_back(r * (r * (p - t)) + t);
    const Overlap bad = overlap(ref, wrong);
    EXPECT_TRUE(bad.median_mm > 1.0 || bad.fraction < ok.fraction / 3) << bad.median_mm << " " << bad.fraction;
    std::printf("[ geometry ] %s -> bun000: median %.3f mm, %.0f%% within 5 mm (R untransposed: %.3f mm, %.0f%%)\n",
                m.scans[i].name.c_str(), ok.median_mm, 100 * ok.fraction, bad.median_mm, 100 * bad.fraction);
  }
}

TEST(PoseGeometry, KittiGridSamplesAreTheLidarPoints) {
  // Every lidar point inside the grid's window falls in a cell whose range is at most its own
  // (the nearest point wins) and whose ray is within one cell of the point's direction.
  const TexelModel m = load_dataset(test::kitti_dir());
  const TexelImage& s = m.scans[0];
  const auto& g = s.grid.sphere;
  const double daz = (g.az_max - g.az_min) / s.grid.w, del = (g.el_max - g.el_min) / s.grid.h;
  std::ifstream f(test::kitti_dir() / "velodyne" / "000000.bin", std::ios::binary);
  const std::string bin((std::istreambuf_iterator<char>(f)), {});
  size_t checked = 0;
  std::vector<bool> matched(s.range.size(), false);
  for (size_t i = 0; i < bin.size() / 16; ++i) {
    float x[3];
    std::memcpy(x, bin.data() + 16 * i, sizeof x);
    const Vec3d p_sensor(-x[1], x[2], -x[0]);
    const double r = p_sensor.norm();
    const double az = std::atan2(p_sensor.x(), -p_sensor.z()), el = std::asin(p_sensor.y() / r);
    if (az < g.az_min || az >= g.az_max || el < g.el_min || el > g.el_max) continue;
    const int u = static_cast<int>((az - g.az_min) / daz), v = std::min(s.grid.h - 1, static_cast<int>((g.el_max - el) / del));
    ASSERT_TRUE(s.valid(u, v));
    const float cell = s.range[s.index(u, v)];
    ASSERT_LE(cell, r + 1e-4);
    if (std::abs(cell - r) < 1e-4) matched[s.index(u, v)] = true;
    const double angle = std::acos(std::clamp(s.unit_ray(u, v).dot(p_sensor / r), -1.0, 1.0));
    ASSERT_LT(angle, std::hypot(daz, del));
    ++checked;
  }
  EXPECT_GT(checked, 25000u);
  // Each filled cell holds the range of a real point that falls in it.
  EXPECT_EQ(static_cast<size_t>(std::count(matched.begin(), matched.end(), true)), s.valid_count());
}

