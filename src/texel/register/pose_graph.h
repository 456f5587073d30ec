#pragma once
// The global step of `texel register` (docs/REGISTER.md): a linear pose graph over the pairwise
// ICP results, and the block system of the joint (multi-view) point-to-plane refinement. Scans
// marked fixed keep their pose (the anchor), so errors do not accumulate along a chain.
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "texel/register/icp.h"

namespace texel::reg {

// A pairwise result: a's correction delta (world twist, b held fixed) and its information
// (the point-to-plane Gauss-Newton matrix for a's twist at the optimum).
struct GraphEdge {
  size_t a = 0, b = 0;
  Vec6 delta = Vec6::Zero();
  Mat6 information = Mat6::Zero();
};

// Minimises sum over edges of (xi_a - xi_b - delta)^T I (xi_a - xi_b - delta) with xi = 0 for
// fixed scans; returns one twist per scan (zero for fixed ones).
std::vector<Vec6> solve_pose_graph(size_t scans, const std::vector<GraphEdge>& edges, const std::vector<bool>& fixed);

// The joint system over every scan's twist: H xi = -g.
struct JointSystem {
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  explicit JointSystem(size_t scans) : H(Eigen::MatrixXd::Zero(6 * scans, 6 * scans)), g(Eigen::VectorXd::Zero(6 * scans)) {}
  // The terms of src's points matched into dst (dst's Jacobian is minus src's).
  void add(size_t src, size_t dst, const PairTerms& t);
  // The twists with fixed scans held at zero; each scan's diagonal block damped as damped().
  std::vector<Vec6> solve(const std::vector<bool>& fixed, const IcpParams& params) const;
  // Per world cell: the sum of the scores (w r J) of every term filed there, over all scans' twists.
  std::unordered_map<uint64_t, Eigen::VectorXd> scores;
  // Adds t.scores (accumulate with a score cell) to src's twist and their negative to dst's.
  void add_scores(size_t src, size_t dst, const PairTerms& t);
  // Each free scan's marginal 6x6 block of the cluster-robust (sandwich) covariance
  // H^-1 (sum over cells of s s^T) H^-1, fixed scans held at zero (zero blocks for them).
  std::vector<Mat6> covariance(const std::vector<bool>& fixed) const;
};

// Smallest over largest eigenvalue of a symmetric 6x6 shape matrix (1: all six directions
// constrained alike, ~0: a direction is unconstrained).
double eigen_ratio(const Mat6& m);
// The smallest eigenvalue of m over noise_floor (infinity when the floor is 0: noise-free).
double noise_ratio(const Mat6& m, double noise_floor);

}  // namespace texel::reg
