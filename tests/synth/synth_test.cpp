// The synthesiser's CPU parts: random numbers, pose generators, the beam footprint, options.
#include <gtest/gtest.h>

#include <cmath>

#include "support/test_support.h"
#include "synth/synth_support.h"
#include "texel/core/error.h"
#include "texel/io/atomic_file.h"
#include "texel/synth/poses.h"
#include "texel/synth/rng.h"
#include "texel/synth/sensor.h"

using namespace texel;
using namespace texel::synth;

TEST(SynthRng, SameSeedSameSequenceAndStandardNormals) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const double x = a.normal();
    EXPECT_EQ(x, b.normal());
    differs |= x != c.normal();
  }
  EXPECT_TRUE(differs);
  Rng r(7);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(sd, 1.0, 0.01);
  EXPECT_NE(derive_seed(1, 1, 0), derive_seed(1, 1, 1));
  EXPECT_NE(derive_seed(1, 1, 0), derive_seed(1, 2, 0));
}

namespace {

double min_distance_to_scans(const Mat4d& t, const PoseSet& set) {
  double best = 1e300;
  for (const Mat4d& s : set.scans) best = std::min(best, (t.block<3, 1>(0, 3) - s.block<3, 1>(0, 3)).norm());
  return best;
}

// The camera looks along its -z axis: the target must lie on that ray.
double aim_error(const Mat4d& pose, const Vec3d& target) {
  const Vec3d to = (target - pose.block<3, 1>(0, 3)).normalized();
  return (to + pose.block<3, 1>(0, 2)).norm();
}

}  // namespace

TEST(SynthPoses, RingAimsAtTargetWithinRadiusRangeAndTestsBetweenScans) {
  ViewHint h;
  h.target = Vec3d(1, 2, 3);
  h.radius_min = 2;
  h.radius_max = 3;
  h.height = 0.5;
  for (int scans : {1, 2, 5, 6}) {
    for (int tests : {1, 3, 7, 12}) {
      const PoseSet set = make_poses({}, h, scans, tests, 1);
      ASSERT_EQ(set.scans.size(), static_cast<size_t>(scans));
      ASSERT_EQ(set.tests.size(), static_cast<size_t>(tests));
      for (const Mat4d& p : set.scans) {
        EXPECT_TRUE(is_rigid(p));
        EXPECT_LT(aim_error(p, h.target), 1e-9);
        const Vec3d d = p.block<3, 1>(0, 3) - h.target;
        EXPECT_NEAR(d.y(), 0.5, 1e-9);
        const double horiz = std::hypot(d.x(), d.z());
        EXPECT_GE(horiz, 2 - 1e-9);
        EXPECT_LE(horiz, 3 + 1e-9);
      }
      for (const Mat4d& t : set.tests) {
        EXPECT_LT(aim_error(t, h.target), 1e-9);
        EXPECT_GT(min_distance_to_scans(t, set), 0.05) << scans << " scans, " << tests << " tests";
      }
    }
  }
}

TEST(SynthPoses, ArcStaysInsideAzimuthRange) {
  ViewHint h;
  h.az_min_deg = 20;
  h.az_max_deg = 70;
  h.radius_min = h.radius_max = 3;
  for (const PoseKind kind : {PoseKind::Ring, PoseKind::Cap}) {
    PoseOptions o;
    o.kind = kind;
    const PoseSet set = make_poses(o, h, 6, 5, 3);
    for (const auto* list : {&set.scans, &set.tests})
      for (const Mat4d& p : *list) {
        const Vec3d d = p.block<3, 1>(0, 3) - h.target;
        const double az = std::atan2(d.z(), d.x()) * 180 / M_PI;
        EXPECT_GE(az, 20 - 1e-9);
        EXPECT_LE(az, 70 + 1e-9);
      }
    for (const Mat4d& t : set.tests) EXPECT_GT(min_distance_to_scans(t, set), 1e-3);
  }
}

TEST(SynthPoses, CapDependsOnSeedAndKeepsDistanceAndPolarRange) {
  ViewHint h;
  h.radius_min = 2;
  h.radius_max = 2;
  h.height = 0;
  h.polar_min_deg = 40;
  h.polar_max_deg = 80;
  PoseOptions o;
  o.kind = PoseKind::Cap;
  const PoseSet a = make_poses(o, h, 8, 4, 1), b = make_poses(o, h, 8, 4, 1), c = make_poses(o, h, 8, 4, 2);
  EXPECT_TRUE(a.scans[3].isApprox(b.scans[3]));
  EXPECT_FALSE(a.scans[3].isApprox(c.scans[3]));
  for (const Mat4d& p : a.scans) {
    const Vec3d d = p.block<3, 1>(0, 3) - h.target;
    EXPECT_NEAR(d.norm(), 2, 1e-9);
    const double polar = std::acos(d.y() / d.norm()) * 180 / M_PI;
    EXPECT_GE(polar, 40 - 1e-6);
    EXPECT_LE(polar, 80 + 1e-6);
  }
}

TEST(SynthPoses, PoseFileAndTestViewsInterpolated) {
  const auto dir = test::temp_dir();
  std::vector<Mat4d> in = {look_at(Vec3d(3, 1, 0), Vec3d::Zero()), look_at(Vec3d(0, 1, 3), Vec3d::Zero()),
                           look_at(Vec3d(-3, 1, 0), Vec3d::Zero())};
  PoseOptions o;
  o.kind = PoseKind::File;
  o.file = test::write_pose_file(dir, in);
  const PoseSet set = make_poses(o, ViewHint{}, 99, 2, 1);
  ASSERT_EQ(set.scans.size(), 3u);
  EXPECT_TRUE(set.scans[1].isApprox(in[1], 1e-12));
  ASSERT_EQ(set.tests.size(), 2u);
  EXPECT_TRUE((set.tests[0].block<3, 1>(0, 3).isApprox(Vec3d(1.5, 1, 1.5))));
  for (const Mat4d& t : set.tests) EXPECT_TRUE(is_rigid(t));

  const auto bad = dir / "bad.json";
  write_file_atomic(bad, R"({"frames": [{"transform_matrix": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})");
  try {
    read_pose_file(bad);
    FAIL() << "non-rigid pose accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("frame 0"), std::string::npos) << e.what();
  }

  // texel's own true_poses.json is not a pose file: its key is named.
  write_file_atomic(bad, R"({"frames": [{"transform_matrix_true": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})");
  try {
    read_pose_file(bad);
    FAIL() << "a frame without transform_matrix accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 0: missing 'transform_matrix' (a true_poses.json"), std::string::npos) << e.what();
  }

  // A pose file is held to --scans' bound: each frame becomes a rendered scan.
  std::string many = R"({"frames": [)";
  for (int i = 0; i < 10001; ++i) many += std::string(i ? "," : "") + R"({"transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})";
  const auto huge = dir / "many.json";
  write_file_atomic(huge, many + "]}");
  try {
    read_pose_file(huge);
    FAIL() << "10001 poses accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("10001 frames"), std::string::npos) << e.what();
  }
}

TEST(SynthPoses, PerturbationHasExactMagnitude) {
  const Mat4d p = look_at(Vec3d(1, 2, 3), Vec3d::Zero());
  for (uint64_t seed = 0; seed < 5; ++seed) {
    const Mat4d q = perturb_pose(p, 2.0, 0.05, seed);
    EXPECT_TRUE(is_rigid(q));
    const Eigen::AngleAxisd aa(Mat3d(p.block<3, 3>(0, 0).transpose() * q.block<3, 3>(0, 0)));
    EXPECT_NEAR(aa.angle() * 180 / M_PI, 2.0, 1e-9);
    EXPECT_NEAR((q.block<3, 1>(0, 3) - p.block<3, 1>(0, 3)).norm(), 0.05, 1e-12);
  }
  EXPECT_FALSE(perturb_pose(p, 2, 0.05, 1).isApprox(perturb_pose(p, 2, 0.05, 2)));
}

TEST(SynthBeam, FootprintMixesOnlyAcrossEdgesAndDropsMostlyEmptyPixels) {
  const int w = 12, h = 4, m = 5;
  // Left half at 2 m, right half at 3 m; a hole (no hit) in the top-right corner.
  ImageF hi(w * m, h * m, 1, 0.0f);
  for (int y = 0; y < h * m; ++y)
    for (int x = 0; x < w * m; ++x) hi.at(x, y) = x < w * m / 2 ? 2.0f : 3.0f;
  for (int y = 0; y < m; ++y)
    for (int x = w * m - 2 * m; x < w * m; ++x) hi.at(x, y) = 0.0f;
  const ImageF out = beam_footprint(hi, w, h, m, 0.8, 0);
  int mixed = 0;
  for (int v = 1; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float r = out.at(u, v);
      ASSERT_GE(r, 2.0f - 1e-6f);
      ASSERT_LE(r, 3.0f + 1e-6f);
      const bool is_mixed = r > 2.001f && r < 2.999f;
      mixed += is_mixed;
      if (u < w / 2 - 2 || u > w / 2 + 1) {
        EXPECT_FALSE(is_mixed) << u;  // far from the edge: pure
      }
    }
  EXPECT_GE(mixed, 2 * (h - 1));  // both pixels beside the edge in every row
  EXPECT_EQ(out.at(w - 1, 0), 0.0f);  // inside the hole
  EXPECT_GT(out.at(0, 0), 0.0f);
  // max range: everything beyond 2.5 m is lost, the left half stays pure 2 m.
  const ImageF near_only = beam_footprint(hi, w, h, m, 0.8, 2.5);
  EXPECT_EQ(near_only.at(w - 1, 2), 0.0f);
  EXPECT_NEAR(near_only.at(0, 2), 2.0f, 1e-6);
  EXPECT_NEAR(near_only.at(w / 2 - 1, 2), 2.0f, 1e-6);  // mixes only over hits
  EXPECT_EQ(beam_oversample(0, 100, 100, 9, 4096), 1);
  EXPECT_EQ(beam_oversample(0.5, 100, 100, 9, 4096) % 2, 1);
  EXPECT_LE(beam_oversample(0.1, 1000, 800, 9, 4096) * 1000, 4096);
}

TEST(SynthOptions, CheckRejectsBadValues) {
  SynthOptions ok;
  EXPECT_NO_THROW(ok.Check());
  auto expect_bad = [](auto change, const char* what) {
    SynthOptions o;
    change(o);
    try {
      o.Check();
      ADD_FAILURE() << "accepted " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_bad([](SynthOptions& o) { o.scans = 0; }, "--scans");
  expect_bad([](SynthOptions& o) { o.color_w = 0; }, "--color-size");
  expect_bad([](SynthOptions& o) { o.ladar.dropout = 1.5; }, "--dropout");
  expect_bad([](SynthOptions& o) { o.ladar.sigma0 = -1; }, "--noise");
  expect_bad([](SynthOptions& o) { o.ladar.beam_sigma = NAN; }, "--beam");
  expect_bad([](SynthOptions& o) { o.supersample = 0; }, "--supersample");
  expect_bad([](SynthOptions& o) { o.pose_error_m = -0.1; }, "--pose-error");
  expect_bad([](SynthOptions& o) { o.poses.radius_min = 3, o.poses.radius_max = 2; }, "--radius");
  expect_bad([](SynthOptions& o) { o.distortion.k1 = NAN; }, "--distortion");
  // At --fov 60 the 320x240 image's corner lies at r = 0.72; k1 = -0.8 folds at r = 0.65.
  expect_bad([](SynthOptions& o) { o.distortion.k1 = -0.8; }, "folds inside");
  const Intrinsics kd = ok.depth_intrinsics(), kc = ok.color_intrinsics();
  EXPECT_NEAR(kd.fx / kc.fx, static_cast<double>(ok.depth_w) / ok.color_w, 1e-12);
  EXPECT_NEAR(kd.cx, ok.depth_w / 2.0, 1e-12);
}

// Through a lens the colour camera carries the distortion and the ladar stays a pinhole that spans
// the lens's (here wider, barrel) field.
TEST(SynthOptions, LensDistortsTheCameraNotTheLadar) {
  SynthOptions o;
  o.distortion.k1 = -0.2;
  o.distortion.p1 = 0.001;
  const Intrinsics kc = o.color_intrinsics(), kd = o.depth_intrinsics(), kt = o.test_intrinsics();
  EXPECT_EQ(kc.distortion, o.distortion);
  EXPECT_EQ(kt.distortion, o.distortion);
  EXPECT_FALSE(kd.distortion.any());
  EXPECT_EQ(kd.w, o.depth_w);
  EXPECT_EQ(kd.h, o.depth_h);
  // The colour image's corner ray lies inside the ladar's grid, which a pinhole of the camera's own
  // focal length would miss.
  const Vec2d corner = *kc.distortion.undistort({(0 - kc.cx) / kc.fx, (0 - kc.cy) / kc.fy});
  EXPECT_GE(kd.fx * corner.x() + kd.cx, 0.0);
  EXPECT_GE(kd.fy * corner.y() + kd.cy, 0.0);
  EXPECT_LT(kc.scaled_to(o.depth_w, o.depth_h).fx * corner.x() + kd.w / 2.0, 0.0);
}

// Ground-truth views of another size: the same field of view at the same aspect; at another
// aspect the vertical field of view and square pixels (a 4:3 camera's 16:9 views are not stretched).
TEST(SynthOptions, TestViewIntrinsicsKeepThePixelsSquare) {
  SynthOptions o;
  o.color_w = 640, o.color_h = 480;
  const Intrinsics k = o.color_intrinsics();
  o.test_w = 1280, o.test_h = 960;
  Intrinsics t = o.test_intrinsics();
  EXPECT_DOUBLE_EQ(t.fx, 2 * k.fx);
  EXPECT_DOUBLE_EQ(t.fy, 2 * k.fy);
  o.test_w = 1280, o.test_h = 720;
  t = o.test_intrinsics();
  EXPECT_EQ(t.w, 1280);
  EXPECT_EQ(t.h, 720);
  EXPECT_DOUBLE_EQ(t.fx / t.fy, k.fx / k.fy);
  EXPECT_DOUBLE_EQ(t.fy, 1.5 * k.fy);  // the vertical field of view
  EXPECT_DOUBLE_EQ(t.cx / t.w, k.cx / k.w);
  EXPECT_DOUBLE_EQ(t.cy / t.h, k.cy / k.h);
}
