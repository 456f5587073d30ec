// `texel register` on CPU-made scans (analytic ray casting, no GL): accuracy of the refined poses,
// the degenerate cases (one scan, no overlap, a plane), the CLI's output dataset and report.
#include <algorithm>
#include <cstdio>
#include <functional>
#include <numeric>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "register/analytic_scans.h"
#include "support/test_support.h"
#include "texel/core/error.h"
#include "texel/io/dataset.h"
#include "texel/register/register.h"

using namespace texel;
using namespace texel::test;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::vector<Mat4d> poses_of(const TexelModel& m) {
  std::vector<Mat4d> p;
  for (const auto& s : m.scans) p.push_back(s.world_from_color);
  return p;
}

void expect_unchanged(const TexelModel& m, const std::vector<Mat4d>& poses) {
  ASSERT_EQ(m.scans.size(), poses.size());
  for (size_t k = 0; k < poses.size(); ++k) {
    EXPECT_TRUE(m.scans[k].world_from_color == poses[k]) << "scan " << k;
    EXPECT_FALSE(m.scans[k].extra.contains("texel_transform_matrix_before")) << "scan " << k;
  }
}

// Worst rotation (deg) / translation (m) error of poses relative to scan 0, against the truth.
std::pair<double, double> worst_error(const std::vector<Mat4d>& poses, const std::vector<Mat4d>& truth) {
  double deg = 0, m = 0;
  for (size_t k = 0; k < truth.size(); ++k) {
    const auto [d, t] = relative_pose_error(poses[0], poses[k], truth[0], truth[k]);
    deg = std::max(deg, d);
    m = std::max(m, t);
  }
  return {deg, m};
}

void check_accuracy(DepthType type, reg::Method method, double noise_scale = 1, double tol_deg = 0.1, double tol_m = 0.002,
                    double error_scale = 1) {
  AnalyticOptions o;
  o.sigma0 *= noise_scale;
  o.sigma1 *= noise_scale;
  o.depth_type = type;
  o.pose_error_deg = 1 * error_scale;
  o.pose_error_m = 0.02 * error_scale;
  AnalyticScene sc = make_analytic_scene(o);
  const auto written = poses_of(sc.model);
  reg::RegisterOptions ro;
  ro.method = method;
  // Under the sanitizers 4800 points per scan, not 19200: the same accuracy bounds hold, but not the
  // noise-free room's: at stride 2 its pose graph leaves scan 2 about 20 mm off and the joint step's
  // correction (to 2.2 mm) moves it 1.3 correspondence gates, which the wander check refuses
  // (docs/REGISTER.md "The joint step's reach"), so that one keeps stride 1.
  if (sanitize_run() && noise_scale > 0) ro.stride = 2;
  ro.progress = false;
  const reg::RegisterReport r = reg::register_model(sc.model, ro);
  std::fputs(reg::format_report(r).c_str(), stdout);
  if (error_scale < 0.01) {  // from (nearly) the truth: "did not lower the residual" may keep the poses
    const auto [ad, am] = worst_error(poses_of(sc.model), sc.truth);
    EXPECT_LT(ad, tol_deg);
    EXPECT_LT(am, tol_m);
    return;
  }
  ASSERT_TRUE(r.refined) << r.message;
  const auto [bd, bm] = worst_error(written, sc.truth);
  const auto [ad, am] = worst_error(poses_of(sc.model), sc.truth);
  std::printf("analytic room (%s depth, %s): worst pose error relative to scan 0: before %.3f deg %.1f mm, after %.4f deg %.2f mm\n",
              type == DepthType::Z ? "z" : "range", reg::to_string(method).c_str(), bd, 1e3 * bm, ad, 1e3 * am);
  EXPECT_LT(ad, tol_deg);
  EXPECT_LT(am, tol_m);
  for (size_t k = 1; k < sc.model.scans.size(); ++k) {
    EXPECT_TRUE(sc.model.scans[k].extra.contains("texel_transform_matrix_before")) << k;
    EXPECT_TRUE(is_rigid(sc.model.scans[k].world_from_color, 1e-9)) << k;
  }
  EXPECT_TRUE(sc.model.scans[0].world_from_color == written[0]);  // the anchor keeps its pose
}

}  // namespace

// Known weakness of this analytic scene (see docs/REGISTER.md): the cameras on the far half of the
// ring share with the near half almost only the floor and object tops, so the shift along the ring's
// x axis between the two halves is constrained only by the sphere and converges to ~5-10 mm, not
// the 2 mm reached on `texel synth` scenes (register_gltest). Tolerances here are what it reaches.
TEST(Register, AnalyticRoomRange) { check_accuracy(DepthType::Range, reg::Method::PointToPlane, 1, 0.1, 0.008); }
TEST(Register, AnalyticRoomExact) { check_accuracy(DepthType::Range, reg::Method::PointToPlane, 0, 0.01, 0.012); }
// Noise-free, from the true poses: the method's own noise-free bias on this scene, 1.07 mm (0.78
// mm before session 25's curvature correction, docs/REGISTER.md "Curved surfaces"; the far scans
// are held along one axis by the sphere alone, 1-sigma 0.66 mm); before session 5's crease test
// the refinement was rejected here (the loss did not fall) and the poses stayed exactly put.
TEST(Register, TruePosesStayPut) { check_accuracy(DepthType::Range, reg::Method::PointToPlane, 0, 0.01, 0.0015, 1e-3); }
TEST(Register, AnalyticRoomZ) { check_accuracy(DepthType::Z, reg::Method::PointToPlane, 1, 0.1, 0.008); }
TEST(Register, AnalyticRoomColored) { check_accuracy(DepthType::Range, reg::Method::Colored, 1, 0.2, 0.012); }

// Exact scans of the room under a declared range noise (2 mm + 1.5 mm/m^2), from the true poses:
// the windows' mean planes lie inside the sphere by their sagitta, which differs between scans at
// other distances; the quadric fit puts the points back on the surface (docs/REGISTER.md "Curved
// surfaces").
TEST(Register, ACurvedSurfaceUnderDeclaredNoiseIsNotBiased) {
  AnalyticOptions o;
  o.sigma0 = o.sigma1 = 0;
  AnalyticScene sc = make_analytic_scene(o);
  for (TexelImage& s : sc.model.scans) {
    s.noise.sigma0 = 0.002;
    s.noise.sigma1 = 0.0015;
  }
  reg::RegisterOptions ro;
  ro.progress = false;
  const reg::RegisterReport r = reg::register_model(sc.model, ro);
  const auto [deg, m] = worst_error(poses_of(sc.model), sc.truth);
  std::printf("exact room, declared noise, from the truth: worst %.4f deg %.2f mm (%s)\n", deg, 1e3 * m,
              r.refined ? "refined" : "unchanged");
  EXPECT_LT(m, 0.0005);  // 4.4 mm before the curvature fit
  EXPECT_LT(deg, 0.01);
}

TEST(Register, FixedScanIsTheAnchor) {
  AnalyticOptions o;
  o.pose_error_deg = 1;
  o.pose_error_m = 0.02;
  AnalyticScene sc = make_analytic_scene(o);
  const auto written = poses_of(sc.model);
  reg::RegisterOptions ro;
  ro.fix_scan = 3;
  if (sanitize_run()) ro.stride = 2;  // see check_accuracy
  const auto r = reg::register_model(sc.model, ro);
  ASSERT_TRUE(r.refined) << r.message;
  EXPECT_TRUE(sc.model.scans[3].world_from_color == written[3]);
  EXPECT_TRUE(r.scans[3].fixed);
  EXPECT_EQ(r.scans[3].rotation_deg, 0.0);
  for (size_t k = 0; k < written.size(); ++k) {
    if (k == 3) continue;
    const auto [d, t] = relative_pose_error(sc.model.scans[3].world_from_color, sc.model.scans[k].world_from_color,
                                            sc.truth[3], sc.truth[k]);
    // At the sanitizers' stride 2 the far scans end 0.107 degrees off since the curvature fit
    // (docs/REGISTER.md "Curved surfaces"; about a quarter of the points, on a room held along one
    // axis by its sphere).
    EXPECT_LT(d, sanitize_run() ? 0.12 : 0.1) << k;
    EXPECT_LT(t, 0.008) << k;  // see AnalyticRoomRange
    EXPECT_GT(r.scans[k].rotation_deg, 0.1) << k;  // it was corrected
  }
}

TEST(Register, SingleScanIsNothingToRefine) {
  AnalyticOptions o;
  o.scans = 1;
  AnalyticScene sc = make_analytic_scene(o);
  const auto before = poses_of(sc.model);
  const auto r = reg::register_model(sc.model, {});
  EXPECT_FALSE(r.refined);
  EXPECT_EQ(r.message, "nothing to refine: a single scan");
  expect_unchanged(sc.model, before);
}

TEST(Register, NoOverlapIsNothingToRefine) {
  AnalyticOptions o;
  o.scans = 2;
  AnalyticScene sc = make_analytic_scene(o);
  // Move the second scan (and its whole view) 100 m away: no point of one is near the other.
  sc.model.scans[1].world_from_color(0, 3) += 100;
  const auto before = poses_of(sc.model);
  const auto r = reg::register_model(sc.model, {});
  EXPECT_FALSE(r.refined);
  EXPECT_NE(r.message.find("no two scans overlap"), std::string::npos) << r.message;
  EXPECT_EQ(r.message.find('\n'), std::string::npos);
  expect_unchanged(sc.model, before);
}

// A plane at three noise levels. Normal noise lifts a plane's free directions (eigenvalue ratio
// 3e-5 at a quarter of the default noise, 9e-4 at the default, 4e-3 at twice it): the ratio to the
// normal-noise floor stays at 0.47-0.55 (rooms and real captures: 1.27 and up, docs/REGISTER.md).
class PlaneNoise : public ::testing::TestWithParam<double> {};

TEST_P(PlaneNoise, APlaneLeavesADegreeOfFreedom) {
  AnalyticOptions o;
  o.scans = 4;
  o.plane_only = true;
  o.sigma0 *= GetParam();
  o.sigma1 *= GetParam();
  o.pose_error_deg = 0.5;
  o.pose_error_m = 0.01;
  AnalyticScene sc = make_analytic_scene(o);
  const auto before = poses_of(sc.model);
  const auto r = reg::register_model(sc.model, {});
  EXPECT_FALSE(r.refined);
  EXPECT_NE(r.message.find("unconstrained"), std::string::npos) << r.message;
  EXPECT_EQ(r.message.find('\n'), std::string::npos);
  std::printf("plane, noise x%.2f: %s\n", GetParam(), r.message.c_str());
  expect_unchanged(sc.model, before);
}

INSTANTIATE_TEST_SUITE_P(Register, PlaneNoise, ::testing::Values(0.25, 1.0, 2.0));

TEST(Register, TheRoomIsWellAboveTheNoiseFloor) {
  AnalyticOptions o;
  o.scans = 6;
  o.pose_error_deg = 1;
  o.pose_error_m = 0.02;
  AnalyticScene sc = make_analytic_scene(o);
  reg::RegisterOptions ro;
  if (sanitize_run()) ro.stride = 2;
  const auto r = reg::register_model(sc.model, ro);
  ASSERT_TRUE(r.refined) << r.message;
  for (const auto& s : r.scans) {
    std::printf("scan %zu: eigenvalue ratio %.3g, noise ratio %.3g\n", s.index, s.eigen_ratio, s.noise_ratio);
    EXPECT_GT(s.noise_ratio, 10.0) << s.index;  // 33-59 measured
  }
}

TEST(Register, BadOptionsAreErrors) {
  AnalyticOptions o;
  o.scans = 2;
  AnalyticScene sc = make_analytic_scene(o);
  reg::RegisterOptions ro;
  ro.fix_scan = 5;
  EXPECT_THROW(reg::register_model(sc.model, ro), Error);
  ro = {};
  ro.max_correspondence_distance = -1;
  EXPECT_THROW(reg::register_model(sc.model, ro), Error);
  EXPECT_THROW(reg::parse_method("nope"), Error);
}

TEST(Register, CliWritesTheDatasetAndTheReport) {
  AnalyticOptions o;
  o.scans = 4;
  o.pose_error_deg = 1;
  o.pose_error_m = 0.02;
  AnalyticScene sc = make_analytic_scene(o);
  const fs::path dir = temp_dir();
  write_dataset(sc.model, dir / "in");
  const auto r = run_cli("register " + shell_quote((dir / "in").string()) + " --out " + shell_quote((dir / "out").string()) +
                         " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json rep = json::parse(r.out);
  EXPECT_TRUE(rep.at("refined").get<bool>());
  ASSERT_EQ(rep.at("scans").size(), 4u);
  EXPECT_GE(rep.at("pairs").size(), 3u);
  for (const json& p : rep.at("pairs")) {
    EXPECT_LE(p.at("rms_after_m").get<double>(), p.at("rms_before_m").get<double>());
    EXPECT_GE(p.at("overlap_after").get<double>(), p.at("overlap_before").get<double>());
  }
  for (const json& js : rep.at("scans")) {  // the fixed scan is the reference: no uncertainty
    const double sigma = js.at("sigma_m").get<double>();
    if (js.at("fixed").get<bool>()) EXPECT_EQ(sigma, 0.0);
    else EXPECT_TRUE(sigma > 0 && sigma < 0.01) << sigma;  // noisy scans, refined to millimetres
  }
  const TexelModel in = load_dataset(dir / "in"), out = load_dataset(dir / "out");
  ASSERT_EQ(out.scans.size(), 4u);
  for (size_t k = 1; k < 4; ++k) {
    ASSERT_TRUE(out.scans[k].extra.contains("texel_transform_matrix_before")) << k;
    const json& b = out.scans[k].extra.at("texel_transform_matrix_before");
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(b[i][j].get<double>(), in.scans[k].world_from_color(i, j), 1e-9);
    EXPECT_FALSE(out.scans[k].world_from_color.isApprox(in.scans[k].world_from_color, 1e-6)) << k;
    EXPECT_EQ(out.scans[k].valid_count(), in.scans[k].valid_count());
  }
  EXPECT_TRUE(out.scans[0].world_from_color.isApprox(in.scans[0].world_from_color, 1e-12));
  // Nothing to refine: exit 0, the one-line message on stderr, the same poses written.
  TexelModel one;
  one.scans.push_back(in.scans[0]);
  write_dataset(one, dir / "one");
  const auto r1 = run_cli("register " + shell_quote((dir / "one").string()) + " --out " + shell_quote((dir / "one-out").string()));
  EXPECT_EQ(r1.code, 0) << r1.err;
  EXPECT_NE(r1.err.find("texel register: nothing to refine: a single scan"), std::string::npos) << r1.err;
  EXPECT_TRUE(fs::exists(dir / "one-out" / "transforms.json"));
  // Errors: exit 1 with one line.
  const auto r2 = run_cli("register " + shell_quote((dir / "in").string()) + " --out " + shell_quote((dir / "x").string()) +
                          " --fix-scan 9");
  EXPECT_EQ(r2.code, 1);
  EXPECT_NE(r2.err.find("--fix-scan 9 is out of range"), std::string::npos) << r2.err;
  EXPECT_FALSE(fs::exists(dir / "x"));
}


// A refinement that lowers the loss can still have left the right minimum: a pair that overlapped
// at the input and lost most of it (rooms and captures keep 97 % or more) marks it.
TEST(Register, APairThatLosesItsOverlapMarksADivergence) {
  auto pair = [](double before, double after) {
    reg::PairReport p;
    p.overlap_before = before, p.overlap_after = after;
    return p;
  };
  EXPECT_FALSE(reg::diverged_pair({pair(0.74, 0.72), pair(0.03, 0.57), pair(0.30, 0.29)}, 0.5));
  EXPECT_FALSE(reg::diverged_pair({pair(0.05, 0.0)}, 0.5));  // too little overlap at the input to judge
  EXPECT_FALSE(reg::diverged_pair({}, 0.5));
  const auto i = reg::diverged_pair({pair(0.74, 0.72), pair(0.68, 0.0), pair(0.4, 0.1)}, 0.5);
  ASSERT_TRUE(i);
  EXPECT_EQ(*i, 1u);
}

// Many overlapping scans: each keeps K of its pairs, its ceil(K/2) of largest overlap and the
// rest spread over its other pairs by overlap rank, so a ring of 40 (overlap falling with the
// distance along the ring, every pair overlapping) keeps O(n K) pairs, its near neighbours and
// some far ones (loop closures), connected; K = 0 or a scan with at most K pairs keeps all.
TEST(Register, ManyScansKeepTheirNearestAndSomeFarPairs) {
  const size_t n = 40;
  auto ring = [&](size_t a, size_t b) { return std::min(b - a, n - (b - a)); };
  std::vector<reg::PairOverlap> pairs;
  for (size_t a = 0; a < n; ++a)
    for (size_t b = a + 1; b < n; ++b) pairs.push_back({a, b, 0.9 - 0.04 * double(ring(a, b))});
  const std::vector<bool> all = reg::select_pairs(n, pairs, 0);
  EXPECT_EQ(std::count(all.begin(), all.end(), true), std::ptrdiff_t(pairs.size()));
  const std::vector<bool> keep = reg::select_pairs(n, pairs, 10);
  ASSERT_EQ(keep.size(), pairs.size());
  std::vector<int> degree(n, 0);
  size_t kept = 0, far = 0;
  std::vector<size_t> parent(n);
  std::iota(parent.begin(), parent.end(), size_t(0));
  std::function<size_t(size_t)> root = [&](size_t k) { return parent[k] == k ? k : parent[k] = root(parent[k]); };
  for (size_t i = 0; i < pairs.size(); ++i) {
    const size_t d = ring(pairs[i].a, pairs[i].b);
    if (d <= 2) {
      EXPECT_TRUE(keep[i]) << pairs[i].a << "-" << pairs[i].b;  // the nearest 4 of every scan
    }
    if (!keep[i]) continue;
    ++kept, ++degree[pairs[i].a], ++degree[pairs[i].b];
    if (d >= 10) ++far;
    parent[root(pairs[i].a)] = root(pairs[i].b);
  }
  std::printf("40 scans, K = 10: %zu of %zu pairs kept, %zu of them 10 or more scans apart\n", kept, pairs.size(), far);
  EXPECT_LE(kept, n * 10);
  EXPECT_GE(kept, n * 10 / 2);
  EXPECT_LT(kept, pairs.size() / 2);
  EXPECT_GE(far, n);  // every scan reaches across the ring
  for (size_t k = 0; k < n; ++k) {
    EXPECT_GE(degree[k], 10) << "scan " << k;
    EXPECT_EQ(root(k), root(0)) << "scan " << k;
  }
  // Two rooms of 12 scans each, every pair within a room overlapping, joined by one weak doorway
  // pair (11-12) that neither scan ranks among its K = 10: the spanning forest keeps it, so the
  // second room stays connected to the first (without it, it was left out and never refined).
  std::vector<reg::PairOverlap> rooms;
  for (size_t room = 0; room < 2; ++room)
    for (size_t a = 0; a < 12; ++a)
      for (size_t b = a + 1; b < 12; ++b) rooms.push_back({12 * room + a, 12 * room + b, 0.5 + 0.01 * double(a + b)});
  rooms.push_back({11, 12, 0.15});
  const std::vector<bool> kr = reg::select_pairs(24, rooms, 10);
  EXPECT_TRUE(kr.back()) << "the doorway pair";
  EXPECT_LT(std::count(kr.begin(), kr.end(), true), std::ptrdiff_t(rooms.size()));
  // A scan with at most K pairs keeps them all (here: 3 scans, K = 2 keeps the 3 pairs since
  // each scan has 2).
  const std::vector<reg::PairOverlap> three{{0, 1, 0.5}, {0, 2, 0.2}, {1, 2, 0.3}};
  const std::vector<bool> all3 = reg::select_pairs(3, three, 2);
  EXPECT_EQ(std::count(all3.begin(), all3.end(), true), 3);
  // A pair stays when either scan keeps it. K = 1: scan 0 keeps 0-3 (0.9) though scan 3 keeps 1-3
  // (0.95); scan 2 has one pair, 0-2; 0-1 is neither scan's choice (1 keeps 1-3).
  const std::vector<reg::PairOverlap> star{{0, 1, 0.3}, {0, 2, 0.2}, {0, 3, 0.9}, {1, 3, 0.95}};
  EXPECT_EQ(reg::select_pairs(4, star, 1), (std::vector<bool>{false, true, true, true}));
}
