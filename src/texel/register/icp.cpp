#include "texel/register/icp.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <nanoflann.hpp>
#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "texel/model/tessellate.h"

namespace texel::reg {

namespace {

struct PointsAdaptor {
  std::vector<Eigen::Vector3f> pts;
  size_t kdtree_get_point_count() const { return pts.size(); }
  float kdtree_get_pt(size_t i, size_t d) const { return pts[i][static_cast<Eigen::Index>(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointsAdaptor>, PointsAdaptor, 3,
                                                   uint32_t>;

constexpr double kTukey = 4.685;  // Tukey biweight constant (95 % efficiency under Gaussian noise)

double grey_at(const ImageU8& img, double x, double y) {
  // Bilinear grey level (mean of the channels, 0..1) at a continuous pixel position (centres at +0.5).
  if (img.empty()) return 0;
  const double fx = std::clamp(x - 0.5, 0.0, img.w - 1.0), fy = std::clamp(y - 0.5, 0.0, img.h - 1.0);
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  const int x1 = std::min(x0 + 1, img.w - 1), y1 = std::min(y0 + 1, img.h - 1);
  const double ax = fx - x0, ay = fy - y0;
  auto g = [&](int u, int v) {
    double s = 0;
    for (int c = 0; c < std::min(img.c, 3); ++c) s += img.at(u, v, c);
    return s / (255.0 * std::min(img.c, 3));
  };
  return (1 - ay) * ((1 - ax) * g(x0, y0) + ax * g(x1, y0)) + ay * ((1 - ax) * g(x0, y1) + ax * g(x1, y1));
}

Eigen::Matrix<double, 6, 1> row_of(const Vec3d& p, const Vec3d& n) {
  Eigen::Matrix<double, 6, 1> j;
  j.head<3>() = p.cross(n);
  j.tail<3>() = n;
  return j;
}

}  // namespace

struct ScanCloud::Tree {
  PointsAdaptor data;
  std::unique_ptr<KdTree> index;
};

bool ScanCloud::nearest(const Vec3d& q, uint32_t& index, double& dist2, double max_dist2) const {
  if (!tree || p.empty()) return false;
  const float qf[3] = {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
  float d2 = 0;
  nanoflann::KNNResultSet<float, uint32_t> result(1);
  result.init(&index, &d2);
  // The search prunes every branch farther than the bound: a point of the source that lies off
  // the target's surface (most of them, where a pair overlaps little) then costs a few nodes, not
  // a walk to whatever is nearest.
  if (max_dist2 < std::numeric_limits<double>::max()) d2 = static_cast<float>(max_dist2);
  tree->index->findNeighbors(result, qf, nanoflann::SearchParams());
  if (result.size() == 0) return false;
  dist2 = d2;
  return true;
}

// The surface's offset along n from the plane (mean, n) at p, from a least-squares quadric
// z = a + b x + c y + d x^2 + e x y + f y^2 over the window's samples that `same_surface` keeps
// (tangent axes about the mean), shrunk by its variance: max(0, 1 - 4 var / z0^2) z0. 0 when the
// fit is not determined (fewer than 10 samples, or a singular system).
template <typename Keep>
double curvature_offset(const TexelImage& s, int u, int v, int k, const Vec3d& n, const Vec3d& mean, const Vec3d& p,
                        Keep&& same_surface) {
  const Vec3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
  // Tangent coordinates in units of the window's half-width, so that the conditioning test means
  // the same at any sample spacing (in metres a 1 mm spacing gave rcond 1e-12).
  const double half = std::max(1e-300, s.range[s.index(u, v)] * s.theta * k);
  constexpr int kMaxRows = 81;  // a window of k <= 4
  std::array<Eigen::Matrix<double, 6, 1>, kMaxRows> a_rows;
  std::array<double, kMaxRows> z_rows;
  int rows = 0;
  Eigen::Matrix<double, 6, 6> ata = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> atz = Eigen::Matrix<double, 6, 1>::Zero();
  for (int dv = -k; dv <= k; ++dv)
    for (int du = -k; du <= k; ++du) {
      const int uj = u + du, vj = v + dv;
      if (rows == kMaxRows || uj < 0 || vj < 0 || uj >= s.grid.w || vj >= s.grid.h || !s.valid(uj, vj) ||
          !same_surface(uj, vj))
        continue;
      const Vec3d q = s.point_sensor(uj, vj) - mean;
      const double x = t1.dot(q) / half, y = t2.dot(q) / half, z = n.dot(q);
      Eigen::Matrix<double, 6, 1>& a = a_rows[static_cast<size_t>(rows)];
      a << 1, x, y, x * x, x * y, y * y;
      z_rows[static_cast<size_t>(rows++)] = z;
      ata += a * a.transpose();
      atz += a * z;
    }
  if (rows < 10) return 0;
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(ata);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-8)) return 0;
  const Eigen::Matrix<double, 6, 1> coef = ldlt.solve(atz);
  const Vec3d q = p - mean;
  const double x = t1.dot(q) / half, y = t2.dot(q) / half;
  Eigen::Matrix<double, 6, 1> a0;
  a0 << 1, x, y, x * x, x * y, y * y;
  // The plane's own part (z = 0 at p) is what the mean already gives: the offset is the fit at p.
  const double z0 = coef.dot(a0);
  double rss = 0;
  for (int i = 0; i < rows; ++i) {
    const double e = z_rows[static_cast<size_t>(i)] - coef.dot(a_rows[static_cast<size_t>(i)]);
    rss += e * e;
  }
  const double noise_var = rss / static_cast<double>(rows - 6);
  const double var = noise_var * a0.dot(ldlt.solve(a0));
  if (!std::isfinite(z0) || !std::isfinite(var)) return 0;
  return std::max(0.0, 1 - 4 * var / (z0 * z0 + 1e-300)) * z0;
}

ScanCloud make_cloud(const TexelImage& s, int stride, bool with_intensity) {
  stride = std::max(1, stride);
  const int w = s.grid.w, h = s.grid.h;
  const std::vector<Vec3f> normals = estimate_normals(s);
  // Normal and position smoothing radius in grid samples, whatever the stride: a window as wide as
  // a stride of 4 rejects every point near a crease or an object as biased, and a synth room of
  // 640x480 scans then kept mostly wall and floor, which let pairs slide (7.5 degrees / 275 mm off).
  const int k = 2;
  ScanCloud c;
  std::vector<int> grid_to_cloud(static_cast<size_t>(w) * h, -1);
  auto jump = [&](int u, int v, int uj, int vj, double r, double sigma) {
    if (uj < 0 || vj < 0 || uj >= w || vj >= h || !s.valid(uj, vj)) return true;
    const double off = std::max(std::abs(uj - u), std::abs(vj - v));
    return std::abs(s.range[s.index(uj, vj)] - r) > 4 * sigma + 8 * r * s.theta * off;
  };
  // Whether the surface ends between (u, v) and its neighbour (u + du, v + dv): a depth jump, the
  // grid's border, or a sample with no return that the surface does not continue past. A dropout
  // inside a surface (the surface resumes one or two samples further on, without a jump) is not
  // an edge: with 20 % random dropout 83 % of the points have a hole among their 8 neighbours, and
  // counting every hole as an edge left no pair overlapping (docs/REGISTER.md "Dropout").
  // (du, dv): a unit grid direction; step: how far along it the neighbour lies (1, or the stride).
  // Holes are bridged by two samples whatever the stride.
  auto edge = [&](int u, int v, int du, int dv, int step, double r, double sigma) {
    for (int m = step; m <= step + 2; ++m) {
      const int um = u + m * du, vm = v + m * dv;
      if (um < 0 || vm < 0 || um >= w || vm >= h) return true;
      if (s.valid(um, vm)) return jump(u, v, um, vm, r, sigma);
    }
    return true;
  };
  for (int v = stride / 2; v < h; v += stride)
    for (int u = stride / 2; u < w; u += stride) {
      if (!s.valid(u, v)) continue;
      const size_t i = s.index(u, v);
      const Vec3d n0 = normals[i].cast<double>();
      if (n0.squaredNorm() < 0.5) continue;
      const double r = s.range[i];
      const double sigma = s.noise.total(r, s.theta), sensor_sigma = s.noise.sensor(r);
      // Smoothed normal and position: the mean over the window's samples on the same surface,
      // the position then moved onto the centre sample's ray plane (n . (p - mean) = 0), so range
      // noise does not steer the nearest-neighbour search.
      Vec3d n = Vec3d::Zero(), mean = Vec3d::Zero();
      int count = 0;
      for (int dv = -k; dv <= k; ++dv)
        for (int du = -k; du <= k; ++du) {
          const int uj = u + du, vj = v + dv;
          if (uj < 0 || vj < 0 || uj >= w || vj >= h || !s.valid(uj, vj)) continue;
          const Vec3d nj = normals[s.index(uj, vj)].cast<double>();
          if (nj.squaredNorm() < 0.5 || nj.dot(n0) < 0.5) continue;
          if (jump(u, v, uj, vj, r, sigma)) continue;
          n += nj;
          mean += s.point_sensor(uj, vj);
          ++count;
        }
      if (n.norm() < 1e-9 || count == 0) continue;
      n.normalize();
      mean /= count;
      // A crease or strong curvature inside the window (a room corner, a box edge): the smoothed
      // normal and position are biased there, so such points are kept out like boundaries: a
      // sample normal more than 25 degrees off the window's, plus the sample normals' expected
      // noise angle (central differences: about atan(sigma / 2 spacing)), at most 37 degrees. A
      // fixed 25 degrees fired on range noise and dropped information (docs/REGISTER.md "Crease
      // test"); a test on the smoothed normals as well dropped more and let the noise-free analytic
      // room slide 24 mm at stride 2.
      const double raw_deg = std::min(37.0, 25.0 + std::atan(sigma / (2 * r * s.theta)) * 180 / M_PI);
      const double raw_cos = std::cos(raw_deg * M_PI / 180);
      bool crease = false;
      for (int dv = -k; dv <= k && !crease; ++dv)
        for (int du = -k; du <= k && !crease; ++du) {
          const int uj = u + du, vj = v + dv;
          if (uj < 0 || vj < 0 || uj >= w || vj >= h || !s.valid(uj, vj)) continue;
          const size_t j = s.index(uj, vj);
          if (normals[j].squaredNorm() < 0.5 || jump(u, v, uj, vj, r, sigma)) continue;
          if (normals[j].cast<double>().dot(n) < raw_cos) crease = true;
        }
      // A second surface in the window (a step, a box top over the floor): samples off the plane.
      for (int dv = -k; dv <= k && !crease; ++dv)
        for (int du = -k; du <= k && !crease; ++du) {
          const int uj = u + du, vj = v + dv;
          if (uj < 0 || vj < 0 || uj >= w || vj >= h || !s.valid(uj, vj) || jump(u, v, uj, vj, r, sigma)) continue;
          const Vec3d q = s.point_sensor(uj, vj) - mean;
          if (std::abs(n.dot(q)) > 4 * sensor_sigma + 0.1 * q.norm()) crease = true;
        }
      bool boundary = crease;
      for (int step : {1, stride})
        for (int dv = -1; dv <= 1 && !boundary; ++dv)
          for (int du = -1; du <= 1 && !boundary; ++du)
            if ((du || dv) && edge(u, v, du, dv, step, r, sigma)) boundary = true;
      const Vec3d ray = s.unit_ray(u, v);
      const double along = n.dot(ray);
      // The centre ray's intersection with the local plane (mean, n); the raw sample at grazing angles.
      Vec3d p = std::abs(along) > 0.2 ? Vec3d(ray * (n.dot(mean) / along)) : s.point_sensor(u, v);
      // On a curved surface the window's mean lies off the surface by its sagitta (h^2 / 3R for a
      // window of half-width h on a sphere of radius R), and scans that see the surface from other
      // distances get other offsets, which pull their poses apart: a quadric fitted over the window
      // gives the surface's offset from the plane at the point, kept as far as it stands out of the
      // fit's noise, so that a plane stays the plane (kept only beyond twice its standard error,
      // shrunk by 1 - 4 var / z0^2). Boundary points are neither sources nor kept targets; without
      // range noise nothing is fitted (docs/REGISTER.md "Curved surfaces").
      if (!boundary && sensor_sigma > 0 && std::abs(along) > 0.2) p += ray * (curvature_offset(s, u, v, k, n, mean, p, [&](int uj, int vj) {
                                               const Vec3d nj = normals[s.index(uj, vj)].cast<double>();
                                               return nj.squaredNorm() >= 0.5 && nj.dot(n0) >= 0.5 &&
                                                      !jump(u, v, uj, vj, r, sigma);
                                             }) / along);
      grid_to_cloud[i] = static_cast<int>(c.p.size());
      c.p.push_back(p);
      c.n.push_back(n);
      c.sigma.push_back(static_cast<float>(sigma));
      c.spacing.push_back(static_cast<float>(r * s.theta * stride));
      c.boundary.push_back(boundary ? 1 : 0);
      if (with_intensity) {
        const auto px = s.color_pixel(p);
        c.intensity.push_back(px ? static_cast<float>(grey_at(s.color, px->x(), px->y())) : -1.0f);
      }
    }
  if (with_intensity) {
    // Tangent-plane intensity gradient from the grid neighbours (Park et al. 2017, eq. 10).
    c.gradient.assign(c.p.size(), Vec3d::Zero());
    for (int v = stride / 2; v < h; v += stride)
      for (int u = stride / 2; u < w; u += stride) {
        const int ci = grid_to_cloud[s.index(u, v)];
        if (ci < 0 || c.intensity[ci] < 0) continue;
        const Vec3d& p = c.p[ci];
        const Vec3d& n = c.n[ci];
        Mat3d A = Mat3d::Zero();
        Vec3d b = Vec3d::Zero();
        int count = 0;
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du) {
            const int uj = u + du * stride, vj = v + dv * stride;
            if ((!du && !dv) || uj < 0 || vj < 0 || uj >= w || vj >= h) continue;
            const int cj = grid_to_cloud[s.index(uj, vj)];
            if (cj < 0 || c.intensity[cj] < 0 || c.n[cj].dot(n) < 0.7) continue;
            Vec3d a = c.p[cj] - p;
            a -= n * n.dot(a);
            A += a * a.transpose();
            b += a * (c.intensity[cj] - c.intensity[ci]);
            ++count;
          }
        if (count < 3) continue;
        A += A.trace() * n * n.transpose();
        Vec3d d = A.ldlt().solve(b);
        d -= n * n.dot(d);
        if (d.allFinite()) c.gradient[ci] = d;
      }
  }
  if (!c.sigma.empty()) {
    std::vector<float> sg = c.sigma;
    std::nth_element(sg.begin(), sg.begin() + sg.size() / 2, sg.end());
    c.median_sigma = sg[sg.size() / 2];
    c.max_sigma = *std::max_element(c.sigma.begin(), c.sigma.end());
    c.max_spacing = *std::max_element(c.spacing.begin(), c.spacing.end());
  }
  auto tree = std::make_shared<ScanCloud::Tree>();
  tree->data.pts.reserve(c.p.size());
  for (const Vec3d& p : c.p) tree->data.pts.push_back(p.cast<float>());
  tree->index = std::make_unique<KdTree>(3, tree->data, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  c.tree = std::move(tree);
  spdlog::debug("cloud of {}x{} at stride {}: {} points, {} on a boundary, crease or second surface", w, h, stride,
                c.size(), std::count(c.boundary.begin(), c.boundary.end(), uint8_t{1}));
  return c;
}

void GapHistogram::add(double gap2) {
  const double bin = (std::log2(std::max(gap2, 1e-30)) + 24) * 8;
  ++count[static_cast<size_t>(std::clamp(bin, 0.0, double(kBins - 1)))];
}

void GapHistogram::add(const GapHistogram& o) {
  for (int b = 0; b < kBins; ++b) count[b] += o.count[b];
}

uint64_t GapHistogram::total() const {
  uint64_t t = 0;
  for (uint32_t c : count) t += c;
  return t;
}

double GapHistogram::median() const {
  const uint64_t t = total();
  if (t == 0) return 0;
  uint64_t below = 0;
  for (int b = 0; b < kBins; ++b) {
    if (2 * (below + count[b]) >= t) {
      // Within the bin, log-linearly by the fraction of its count below the half.
      const double f = count[b] ? (0.5 * double(t) - double(below)) / double(count[b]) : 0.5;
      return std::exp2((b + std::clamp(f, 0.0, 1.0)) / 8.0 - 24);
    }
    below += count[b];
  }
  return 4;
}

void PairTerms::add(const PairTerms& o) {
  H += o.H;
  g += o.g;
  cost += o.cost;
  sources += o.sources;
  inliers += o.inliers;
  sq_sum += o.sq_sum;
  shape_src += o.shape_src;
  shape_dst += o.shape_dst;
  gaps.add(o.gaps);
  for (const auto& [key, v] : o.scores) scores.try_emplace(key, Vec6::Zero()).first->second += v;
}

uint64_t score_cell_key(const Vec3d& p, double cell) {
  auto axis = [&](double x) { return static_cast<uint64_t>(static_cast<int64_t>(std::floor(x / cell)) + (1 << 20)) & 0x1FFFFF; };
  return axis(p.x()) | axis(p.y()) << 21 | axis(p.z()) << 42;
}

PairTerms accumulate(const ScanCloud& src, const Mat4d& T_src, const ScanCloud& dst_in, const Mat4d& T_dst, double distance,
                     const IcpParams& prm, const ShapeFrame* shape_src, const ShapeFrame* shape_dst, double score_cell,
                     size_t source_step) {
  const ScanCloud& dst = dst_in.dense ? *dst_in.dense : dst_in;
  const Mat3d R_src = T_src.block<3, 3>(0, 0), R_dst = T_dst.block<3, 3>(0, 0);
  const Vec3d t_src = T_src.block<3, 1>(0, 3), t_dst = T_dst.block<3, 1>(0, 3);
  const Mat3d R_inv = R_dst.transpose();
  const Vec3d t_inv = -(R_inv * t_dst);
  const double cos_max = std::cos(prm.max_normal_angle_deg * M_PI / 180.0);
  const bool colored = prm.method == Method::Colored && !src.intensity.empty() && !dst.intensity.empty();
  const double lambda = std::clamp(prm.lambda_geometric, 1e-6, 1.0);
  const double photo_scale = (1 - lambda) / lambda;
  const size_t step = std::max<size_t>(1, source_step);
  return tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, (src.size() + step - 1) / step, 512), PairTerms{},
      [&](const tbb::blocked_range<size_t>& range, PairTerms acc) {
        for (size_t i = range.begin() * step; i < range.end() * step && i < src.size(); i += step) {
          if (src.boundary[i]) continue;
          ++acc.sources;
          const Vec3d pw = R_src * src.p[i] + t_src;
          const Vec3d q_dst = R_inv * pw + t_inv;
          uint32_t j = 0;
          double d2 = 0;
          const double s2 = double(src.sigma[i]) * src.sigma[i];
          const double s_est2 = 2 * s2;  // the pair's variance when dst's noise is alike
          const double c_min = std::max(distance, kTukey * std::sqrt(s_est2));
          const double outlier_loss = c_min * c_min / (6 * s_est2);
          // No match beyond the widest gate any of dst's points could have (below).
          const double widest = std::max(distance, 3 * std::sqrt(s2 + double(dst.max_sigma) * dst.max_sigma) +
                                                       dst.max_spacing);
          if (!dst.nearest(q_dst, j, d2, widest * widest * 1.0001) || dst.boundary[j]) {
            acc.cost += outlier_loss;
            continue;
          }
          const double s = std::sqrt(s2 + double(dst.sigma[j]) * dst.sigma[j]);
          const double gate = std::max(distance, 3 * s + dst.spacing[j]);
          const Vec3d nd = R_dst * dst.n[j];
          if (d2 > gate * gate || (R_src * src.n[i]).dot(nd) < cos_max) {
            acc.cost += outlier_loss;
            continue;
          }
          const Vec3d qw = R_dst * dst.p[j] + t_dst;
          const double r = nd.dot(pw - qw);
          const double c = std::max(distance, kTukey * s);
          const double u2 = (r * r) / (c * c);
          if (u2 >= 1) {
            acc.cost += c * c / (6 * s * s);
            continue;
          }
          const double a = 1 - u2;
          acc.cost += c * c / (6 * s * s) * (1 - a * a * a);
          const double wgt = a * a / (s * s);
          const auto J = row_of(pw, nd);
          acc.H.noalias() += wgt * J * J.transpose();
          acc.g.noalias() += wgt * r * J;
          ++acc.inliers;
          acc.sq_sum += r * r;
          Vec6 score = wgt * r * J;
          if (colored && src.intensity[i] >= 0 && dst.intensity[j] >= 0) {
            const Vec3d& grad = dst.gradient[j];
            const double rc = dst.intensity[j] + grad.dot(q_dst - dst.p[j]) - src.intensity[i];
            const double k = 1.345 * prm.sigma_intensity;  // Huber
            const double hw = std::abs(rc) <= k ? 1.0 : k / std::abs(rc);
            const double wc = photo_scale * hw / (s * s);
            const auto Jc = row_of(pw, Vec3d(R_dst * grad));
            acc.H.noalias() += wc * Jc * Jc.transpose();
            acc.g.noalias() += wc * rc * Jc;
            score += wc * rc * Jc;
          }
          if (score_cell > 0) acc.scores.try_emplace(score_cell_key(pw, score_cell), Vec6::Zero()).first->second += score;
          if (shape_src || shape_dst) acc.gaps.add((R_src * src.n[i] - nd).squaredNorm());
          if (shape_src) {
            const auto Js = row_of((pw - shape_src->c) / shape_src->L, nd);
            acc.shape_src.noalias() += Js * Js.transpose();
          }
          if (shape_dst) {
            const auto Jd = row_of((qw - shape_dst->c) / shape_dst->L, nd);
            acc.shape_dst.noalias() += Jd * Jd.transpose();
          }
        }
        return acc;
      },
      [](PairTerms x, const PairTerms& y) {
        x.add(y);
        return x;
      });
}

Mat6 damped(const Mat6& H, const IcpParams& prm) {
  const double t = H.block<3, 3>(3, 3).trace() / 3;
  Vec6 d;
  const double L2 = prm.rotation_scale * prm.rotation_scale;
  d << L2, L2, L2, 1, 1, 1;
  Mat6 out = H;
  out.diagonal() += prm.damping * t * d;
  return out;
}

Mat4d twist_to_matrix(const Vec6& xi) {
  Mat4d m = Mat4d::Identity();
  const Vec3d w = xi.head<3>();
  const double a = w.norm();
  if (a > 0) m.block<3, 3>(0, 0) = Eigen::AngleAxisd(a, w / a).toRotationMatrix();
  m.block<3, 1>(0, 3) = xi.tail<3>();
  return m;
}

Vec6 matrix_to_twist(const Mat4d& m) {
  const Eigen::AngleAxisd aa(Mat3d(m.block<3, 3>(0, 0)));
  Vec6 xi;
  xi.head<3>() = aa.axis() * aa.angle();
  xi.tail<3>() = m.block<3, 1>(0, 3);
  return xi;
}

std::vector<double> distance_schedule(const IcpParams& prm, double floor_distance) {
  std::vector<double> out;
  double d = prm.max_distance;
  for (int k = 0; k < std::max(1, prm.stages); ++k, d *= 0.5) {
    const double x = std::max(d, floor_distance);
    if (out.empty() || x < out.back() - 1e-12) out.push_back(x);
  }
  return out;
}

PairIcpResult pair_icp(const ScanCloud& a, const Mat4d& T_a, const ScanCloud& b, const Mat4d& T_b,
                       const std::vector<double>& schedule, const IcpParams& prm) {
  PairIcpResult res;
  res.T_a = T_a;
  for (const double d : schedule) {
    StallGuard stall;
    Mat4d best_T = res.T_a;
    for (int it = 0; it < prm.max_iterations; ++it) {
      const PairTerms ab = accumulate(a, res.T_a, b, T_b, d, prm);
      const PairTerms ba = accumulate(b, T_b, a, res.T_a, d, prm);
      if (ab.inliers + ba.inliers < 12) break;
      const double cost = ab.cost + ba.cost;
      if (stall.improved(cost)) {
        best_T = res.T_a;
      } else if (stall.stalled()) {
        res.T_a = best_T;
        break;
      }
      const Mat6 H = ab.H + ba.H;
      const Vec6 g = ab.g - ba.g;
      const Vec6 xi = damped(H, prm).ldlt().solve(-g);
      if (!xi.allFinite()) break;
      res.T_a = twist_to_matrix(xi) * res.T_a;
      ++res.iterations;
      if (xi.head<3>().norm() < prm.convergence && xi.tail<3>().norm() < prm.convergence) break;
    }
  }
  res.final_ab = accumulate(a, res.T_a, b, T_b, schedule.back(), prm);
  res.final_ba = accumulate(b, T_b, a, res.T_a, schedule.back(), prm);
  res.information = res.final_ab.H + res.final_ba.H;
  return res;
}

}  // namespace texel::reg
