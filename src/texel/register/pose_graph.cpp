#include "texel/register/pose_graph.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace texel::reg {

namespace {

std::vector<Vec6> solve_free(const Eigen::MatrixXd& H, const Eigen::VectorXd& rhs, const std::vector<bool>& fixed) {
  const size_t n = fixed.size();
  std::vector<int> slot(n, -1);
  int m = 0;
  for (size_t k = 0; k < n; ++k)
    if (!fixed[k]) slot[k] = m++;
  std::vector<Vec6> out(n, Vec6::Zero());
  if (m == 0) return out;
  Eigen::MatrixXd A(6 * m, 6 * m);
  Eigen::VectorXd b(6 * m);
  for (size_t i = 0; i < n; ++i) {
    if (slot[i] < 0) continue;
    b.segment<6>(6 * slot[i]) = rhs.segment<6>(6 * i);
    for (size_t j = 0; j < n; ++j)
      if (slot[j] >= 0) A.block<6, 6>(6 * slot[i], 6 * slot[j]) = H.block<6, 6>(6 * i, 6 * j);
  }
  const double damp = 1e-9 * A.trace() / A.rows();
  A.diagonal().array() += damp;
  const Eigen::VectorXd x = A.ldlt().solve(b);
  for (size_t i = 0; i < n; ++i)
    if (slot[i] >= 0) out[i] = x.segment<6>(6 * slot[i]);
  return out;
}

}  // namespace

std::vector<Vec6> solve_pose_graph(size_t scans, const std::vector<GraphEdge>& edges, const std::vector<bool>& fixed) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(6 * scans, 6 * scans);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(6 * scans);
  for (const GraphEdge& e : edges) {
    const Mat6& I = e.information;
    H.block<6, 6>(6 * e.a, 6 * e.a) += I;
    H.block<6, 6>(6 * e.b, 6 * e.b) += I;
    H.block<6, 6>(6 * e.a, 6 * e.b) -= I;
    H.block<6, 6>(6 * e.b, 6 * e.a) -= I;
    const Vec6 Id = I * e.delta;
    rhs.segment<6>(6 * e.a) += Id;
    rhs.segment<6>(6 * e.b) -= Id;
  }
  return solve_free(H, rhs, fixed);
}

void JointSystem::add(size_t src, size_t dst, const PairTerms& t) {
  H.block<6, 6>(6 * src, 6 * src) += t.H;
  H.block<6, 6>(6 * dst, 6 * dst) += t.H;
  H.block<6, 6>(6 * src, 6 * dst) -= t.H;
  H.block<6, 6>(6 * dst, 6 * src) -= t.H;
  g.segment<6>(6 * src) += t.g;
  g.segment<6>(6 * dst) -= t.g;
}

std::vector<Vec6> JointSystem::solve(const std::vector<bool>& fixed, const IcpParams& params) const {
  Eigen::MatrixXd Hd = H;
  for (Eigen::Index k = 0; k < H.rows() / 6; ++k) {
    const Mat6 block = H.block<6, 6>(6 * k, 6 * k);
    Hd.block<6, 6>(6 * k, 6 * k) = damped(block, params);
  }
  return solve_free(Hd, -g, fixed);
}

void JointSystem::add_scores(size_t src, size_t dst, const PairTerms& t) {
  for (const auto& [key, v] : t.scores) {
    Eigen::VectorXd& x = scores.try_emplace(key, Eigen::VectorXd::Zero(H.rows())).first->second;
    x.segment<6>(6 * static_cast<Eigen::Index>(src)) += v;
    x.segment<6>(6 * static_cast<Eigen::Index>(dst)) -= v;
  }
}

std::vector<Mat6> JointSystem::covariance(const std::vector<bool>& fixed) const {
  const size_t n = fixed.size();
  std::vector<Mat6> out(n, Mat6::Zero());
  std::vector<Eigen::Index> rows;
  for (size_t k = 0; k < n; ++k)
    if (!fixed[k])
      for (Eigen::Index j = 0; j < 6; ++j) rows.push_back(6 * static_cast<Eigen::Index>(k) + j);
  if (rows.empty()) return out;
  const Eigen::Index m = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd A(m, m), B = Eigen::MatrixXd::Zero(m, m);
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = 0; j < m; ++j) A(i, j) = H(rows[i], rows[j]);
  Eigen::VectorXd s(m);
  for (const auto& [key, x] : scores) {
    for (Eigen::Index i = 0; i < m; ++i) s(i) = x(rows[i]);
    B.selfadjointView<Eigen::Lower>().rankUpdate(s);
  }
  B = B.selfadjointView<Eigen::Lower>();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(A);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return out;
  const Eigen::MatrixXd Ainv = ldlt.solve(Eigen::MatrixXd::Identity(m, m));
  const Eigen::MatrixXd C = Ainv * B * Ainv;
  Eigen::Index slot = 0;
  for (size_t k = 0; k < n; ++k)
    if (!fixed[k]) out[k] = C.block<6, 6>(6 * slot, 6 * slot), ++slot;
  return out;
}

double eigen_ratio(const Mat6& m) {
  const Eigen::SelfAdjointEigenSolver<Mat6> es(m, Eigen::EigenvaluesOnly);
  const auto ev = es.eigenvalues();
  const double hi = ev.maxCoeff();
  if (!(hi > 0)) return 0;
  return std::max(0.0, ev.minCoeff()) / hi;
}

double noise_ratio(const Mat6& m, double noise_floor) {
  const Eigen::SelfAdjointEigenSolver<Mat6> es(m, Eigen::EigenvaluesOnly);
  const double lo = std::max(0.0, es.eigenvalues().minCoeff());
  if (!(noise_floor > 0)) return lo > 0 ? std::numeric_limits<double>::infinity() : 0.0;
  return lo / noise_floor;
}

}  // namespace texel::reg
