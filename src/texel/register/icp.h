#pragma once
// Point-to-plane ICP between texel scans (docs/REGISTER.md): subsampled range-grid points with
// smoothed range-grid normals, nearest neighbours from a nanoflann k-d tree, a Tukey kernel on
// the noise-normalised point-to-plane residual, coarse-to-fine correspondence distances, and an
// optional photometric (intensity-gradient) term after Park et al. 2017 ("colored").
//
// Poses here are "internal": world_from_sensor moved so that the model's centroid is the origin
// (rotations are then linearised about a nearby point). A pose update is a world-frame twist
// xi = (omega, t) applied on the left: T <- [R(omega) | t] T, so a world point moves by
// p' ~ p + omega x p + t.
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "texel/model/texel_image.h"

namespace texel::reg {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

enum class Method { PointToPlane, Colored };

struct IcpParams {
  Method method = Method::PointToPlane;
  int max_iterations = 20;      // Gauss-Newton iterations per stage (and of the joint refinement)
  double max_distance = 0.1;    // coarsest correspondence distance (metres)
  int stages = 4;               // distances max_distance / 2^k, k = 0..stages-1, floored at the noise
  double max_normal_angle_deg = 45;  // correspondences whose normals differ more are dropped
  double lambda_geometric = 0.968;   // colored: weight of the geometric term (Park et al.)
  double sigma_intensity = 0.03;     // colored: intensity noise (0..1 grey levels)
  double convergence = 1e-5;    // a stage ends when |omega| and |t| (rad, m) fall below this
  // Levenberg-Marquardt style damping: eps * (mean translation curvature) * diag(L^2 x3, 1 x3)
  // is added to every Gauss-Newton matrix, so directions a pair leaves (nearly) unconstrained (a
  // shared floor leaves two shifts and a turn free) do not drift on noise. L: rotation_scale.
  double damping = 1e-4;
  double rotation_scale = 1;    // metres: RMS distance of the points from the internal origin
};

// One scan's subsampled samples in its sensor frame.
struct ScanCloud {
  std::vector<Vec3d> p, n;         // points and unit normals (sensor axes)
  std::vector<float> sigma;        // one-sigma range noise at the point (RangeNoise::total)
  std::vector<float> spacing;      // distance to the next subsampled sample (r theta stride)
  std::vector<uint8_t> boundary;   // next to a hole, a depth jump or the grid border
  std::vector<float> intensity;    // colored: grey level 0..1 at the point's colour pixel
  std::vector<Vec3d> gradient;     // colored: intensity gradient in the tangent plane (per metre)
  double median_sigma = 0;
  struct Tree;                     // nanoflann k-d tree over p (float copies)
  std::shared_ptr<const Tree> tree;
  // The same scan sampled more densely, matched into when this cloud is the target (accumulate):
  // sparse sources against a dense target keep the subsampling's spacing out of the residuals.
  std::shared_ptr<const ScanCloud> dense;
  size_t size() const { return p.size(); }
  float max_sigma = 0, max_spacing = 0;  // the largest sigma and spacing: bound a correspondence's gate
  // Index of the nearest point to q (sensor axes) and its squared distance; false when empty or
  // when none lies within sqrt(max_dist2).
  bool nearest(const Vec3d& q, uint32_t& index, double& dist2,
               double max_dist2 = std::numeric_limits<double>::max()) const;
};

// Every `stride`-th sample of every `stride`-th row with a usable normal.
ScanCloud make_cloud(const TexelImage& scan, int stride, bool with_intensity);

// Log-binned histogram of squared normal gaps, 2^-24 .. 4 (|n_a - n_b|^2 <= 4).
struct GapHistogram {
  static constexpr int kBins = 208;  // 8 bins per octave over 26 octaves
  std::array<uint32_t, kBins> count{};
  void add(double gap2);
  void add(const GapHistogram& o);
  uint64_t total() const;
  double median() const;  // 0 when empty
};

struct PairTerms {
  Mat6 H = Mat6::Zero();  // J^T W J for src's twist (dst's is -J: blocks H, -H, -H, H)
  Vec6 g = Vec6::Zero();  // J^T W r for src's twist
  double cost = 0;        // sum of the robust loss (Tukey), outliers count c^2 / 6 in sigma units
  size_t sources = 0;     // src points tried (not on a boundary)
  size_t inliers = 0;     // with a correspondence inside the gate
  double sq_sum = 0;      // sum of squared point-to-plane residuals of the inliers (m^2)
  // Degeneracy: sum of outer products of [(p - c) x n / L, n] over inliers, per scan of the pair.
  Mat6 shape_src = Mat6::Zero(), shape_dst = Mat6::Zero();
  // With shape_*: over the same inliers, a histogram of |n_src - n_dst|^2 (world frame), for its
  // median (gap_median): the mean is dragged up by the few pairs of normals across a crease.
  GapHistogram gaps;
  // With score_cell > 0: per world cell of that size (packed cell coordinates), the sum of the
  // inliers' score w r J for src's twist, for the cluster-robust covariance (register.cpp).
  std::unordered_map<uint64_t, Vec6> scores;
  void add(const PairTerms& o);
};

struct ShapeFrame {  // a scan's point centroid (internal world) and RMS radius, for shape_*
  Vec3d c = Vec3d::Zero();
  double L = 1;
};

// An iteration whose correspondences flip back and forth never meets the step test: it stalls
// when its cost has not fallen below its best for `patience` iterations (a large
// --max-iterations ran 30000 of them on a glTF box pair for the result that 20 gave); the caller
// then goes back to the pose of the best cost.
struct StallGuard {
  int patience = 10;
  double best = std::numeric_limits<double>::infinity();
  int since_best = 0;
  // Whether `cost` (at the current pose) is a new best; else one more iteration without one.
  bool improved(double cost) {
    if (cost < best * (1 - 1e-9)) return best = cost, since_best = 0, true;
    ++since_best;
    return false;
  }
  bool stalled() const { return since_best >= patience; }
};

// Sums of one directed pair (points of src matched into dst) at the given poses.
// source_step > 1: every source_step-th point of src only (a quick estimate of the overlap).
PairTerms accumulate(const ScanCloud& src, const Mat4d& T_src, const ScanCloud& dst, const Mat4d& T_dst,
                     double distance, const IcpParams& params, const ShapeFrame* shape_src = nullptr,
                     const ShapeFrame* shape_dst = nullptr, double score_cell = 0, size_t source_step = 1);

// The cell key accumulate() files a world point under (21 bits per axis).
uint64_t score_cell_key(const Vec3d& p, double cell);

// H plus the damping above.
Mat6 damped(const Mat6& H, const IcpParams& params);

// Twist <-> rigid transform (rotation vector, translation; not the SE(3) exponential).
Mat4d twist_to_matrix(const Vec6& xi);
Vec6 matrix_to_twist(const Mat4d& m);

// The distance schedule of a pair: max_distance / 2^k floored at `floor_distance`.
std::vector<double> distance_schedule(const IcpParams& params, double floor_distance);

struct PairIcpResult {
  Mat4d T_a;            // a's refined internal pose (b fixed)
  Mat6 information;     // H of both directions at the last stage (a's twist)
  PairTerms final_ab, final_ba;
  int iterations = 0;
};

// Moves a onto b (held fixed), symmetric correspondences, coarse to fine.
PairIcpResult pair_icp(const ScanCloud& a, const Mat4d& T_a, const ScanCloud& b, const Mat4d& T_b,
                       const std::vector<double>& schedule, const IcpParams& params);

}  // namespace texel::reg
