#include "texel/register/register.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <tuple>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include "texel/core/plural.h"
#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/io/json_parse.h"
#include "texel/io/json_write.h"
#include "texel/register/pose_graph.h"

namespace texel::reg {

namespace {

using nlohmann::json;
constexpr const char* kBeforeKey = "texel_transform_matrix_before";

Mat4d translation(const Vec3d& t) {
  Mat4d m = Mat4d::Identity();
  m.block<3, 1>(0, 3) = t;
  return m;
}

// The upper median (0 for none): one rule for the frame's spread and the sample pitch.
template <class T>
T median(std::vector<T> v) {
  if (v.empty()) return T(0);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Which scans set the internal frame (register_model): those whose point centroid lies within
// 10x the median distance of the centroids from their coordinate-wise median. Scans without
// points are left out; with nothing else left, every scan counts.
std::vector<bool> central_scans(const TexelModel& model, const std::vector<ScanCloud>& clouds) {
  const size_t n = clouds.size();
  std::vector<Vec3d> c(n, Vec3d::Zero());
  std::vector<size_t> with;
  for (size_t k = 0; k < n; ++k) {
    if (clouds[k].p.empty()) continue;
    const Mat4d T = model.scans[k].world_from_sensor();
    for (const Vec3d& p : clouds[k].p) c[k] += (T * p.homogeneous()).head<3>();
    c[k] /= static_cast<double>(clouds[k].p.size());
    with.push_back(k);
  }
  std::vector<bool> keep(n, with.empty());
  if (with.empty()) return keep;
  Vec3d m;
  for (int a = 0; a < 3; ++a) {
    std::vector<double> v;
    for (size_t k : with) v.push_back(c[k][a]);
    m[a] = median(v);
  }
  std::vector<double> d;
  for (size_t k : with) d.push_back((c[k] - m).norm());
  const double limit = 10 * median(d);
  for (size_t k : with) keep[k] = (c[k] - m).norm() <= limit || limit == 0;
  for (size_t k : with)
    if (!keep[k]) spdlog::debug("register: scan {} lies {:.3g} m from the others; it does not set the internal frame", k, (c[k] - m).norm());
  return keep;
}

double rotation_deg(const Mat3d& r) {
  return std::acos(std::clamp((r.trace() - 1) / 2, -1.0, 1.0)) * 180.0 / M_PI;
}

struct PairMetrics {
  double overlap = 0, rms = 0, loss = 0;
  size_t sources = 0;
};

PairMetrics metrics_of(const PairTerms& ab, const PairTerms& ba) {
  PairMetrics m;
  m.sources = ab.sources + ba.sources;
  const size_t in = ab.inliers + ba.inliers;
  m.overlap = m.sources ? double(in) / m.sources : 0;
  m.rms = in ? std::sqrt((ab.sq_sum + ba.sq_sum) / in) : 0;
  m.loss = ab.cost + ba.cost;
  return m;
}

}  // namespace

Method parse_method(const std::string& s) {
  if (s == "point-to-plane") return Method::PointToPlane;
  if (s == "colored" || s == "coloured") return Method::Colored;
  throw Error("--method must be point-to-plane or colored, got '" + s + "'");
}

std::string to_string(Method m) { return m == Method::Colored ? "colored" : "point-to-plane"; }

void RegisterOptions::check(size_t scans) const {
  if (scans > 0 && fix_scan >= scans)
    throw Error(fmt::format("--fix-scan {} is out of range: the dataset has {} (0-based)", fix_scan, counted(static_cast<size_t>(scans), "scan")));
  if (max_iterations < 1 || max_iterations > 10000)
    throw Error(fmt::format("--max-iterations must be in 1..10000, got {}", max_iterations));
  // At most 1 km: the world texel accepts spans 1e8 m, but a correspondence radius beyond the
  // scene only squares to overflowing losses (1e300 gave NaN).
  if (!(max_correspondence_distance > 0 && max_correspondence_distance <= 1000))
    throw Error(fmt::format("--max-correspondence-distance must be a number in (0, 1000] metres, got {}",
                            max_correspondence_distance));
  if (stride < 0 || stride > 64) throw Error(fmt::format("--stride must be in 0..64, got {}", stride));
  if (!(min_overlap >= 0 && min_overlap <= 1)) throw Error(fmt::format("min_overlap must be in [0, 1], got {}", min_overlap));
  if (max_neighbours < 0 || max_neighbours > 100000)
    throw Error(fmt::format("--max-neighbours must be in 0..100000 (0 = every overlapping pair), got {}", max_neighbours));
}

std::optional<size_t> diverged_pair(const std::vector<PairReport>& pairs, double fraction) {
  for (size_t i = 0; i < pairs.size(); ++i)
    if (pairs[i].overlap_before >= 0.1 && pairs[i].overlap_after < fraction * pairs[i].overlap_before) return i;
  return std::nullopt;
}

std::vector<bool> select_pairs(size_t scans, const std::vector<PairOverlap>& pairs, int max_neighbours) {
  std::vector<bool> keep(pairs.size(), max_neighbours <= 0);
  if (max_neighbours <= 0) return keep;
  std::vector<std::vector<size_t>> of(scans);
  for (size_t i = 0; i < pairs.size(); ++i) {
    TEXEL_CHECK(pairs[i].a < scans && pairs[i].b < scans && pairs[i].a != pairs[i].b, "select_pairs: a bad pair");
    of[pairs[i].a].push_back(i), of[pairs[i].b].push_back(i);
  }
  const auto K = static_cast<size_t>(max_neighbours);
  for (auto& list : of) {
    if (list.size() <= K) {
      for (size_t j : list) keep[j] = true;
      continue;
    }
    std::sort(list.begin(), list.end(), [&](size_t x, size_t y) {
      return pairs[x].overlap != pairs[y].overlap ? pairs[x].overlap > pairs[y].overlap : x < y;
    });
    const size_t near = (K + 1) / 2, far = K - near, rest = list.size() - near;
    for (size_t j = 0; j < near; ++j) keep[list[j]] = true;
    for (size_t j = 0; j < far; ++j) keep[list[near + (j + 1) * rest / (far + 1)]] = true;
  }
  // A maximum spanning forest (Kruskal, largest overlap first): a bridge that neither scan ranks
  // among its own (a doorway between two rooms of many scans) must not split the model.
  std::vector<size_t> order(pairs.size()), parent(scans);
  std::iota(order.begin(), order.end(), size_t(0));
  std::iota(parent.begin(), parent.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) { return pairs[x].overlap > pairs[y].overlap; });
  const auto root = [&](size_t k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  for (size_t i : order) {
    const size_t ra = root(pairs[i].a), rb = root(pairs[i].b);
    if (ra == rb) continue;
    parent[ra] = rb;
    keep[i] = true;
  }
  return keep;
}

RegisterReport register_model(TexelModel& model, const RegisterOptions& opts) {
  const auto t0 = std::chrono::steady_clock::now();
  auto phase_start = t0;
  const auto phase = [&](const char* what) {  // -vv: where the time goes
    const auto now = std::chrono::steady_clock::now();
    spdlog::debug("register: {} took {:.2f} s", what, std::chrono::duration<double>(now - phase_start).count());
    phase_start = now;
  };
  const size_t n = model.scans.size();
  opts.check(n);
  RegisterReport rep;
  rep.method = to_string(opts.method);
  rep.fix_scan = opts.fix_scan;
  for (size_t k = 0; k < n; ++k) {
    ScanReport s;
    s.index = k;
    s.name = model.scans[k].name;
    s.fixed = k == opts.fix_scan;
    rep.scans.push_back(s);
  }
  auto finish = [&](std::string message) {
    rep.message = std::move(message);
    rep.refined = rep.message.empty();
    if (!rep.refined)
      for (auto& s : rep.scans) s.refined = false, s.rotation_deg = 0, s.translation_m = 0, s.sigma_deg = 0, s.sigma_m = 0;
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return rep;
  };
  if (n < 2) return finish(n == 0 ? "nothing to refine: the dataset has no scans" : "nothing to refine: a single scan");

  IcpParams prm;
  prm.method = opts.method;
  prm.max_iterations = opts.max_iterations;
  prm.max_distance = opts.max_correspondence_distance;

  // Subsampled clouds. The automatic stride keeps about 80k points per scan: the error left along a
  // weakly constrained direction falls with the square root of the point count (640x480 scans of
  // the synth room: worst 3.5 mm at stride 4, 1.6 mm at stride 2; docs/REGISTER.md).
  int stride = opts.stride;
  if (stride == 0) {
    size_t valid = 0;
    for (const auto& s : model.scans) valid = std::max(valid, s.valid_count());
    stride = std::clamp(static_cast<int>(std::lround(std::sqrt(valid / 80000.0))), 1, 4);
  }
  rep.stride = stride;
  // Beyond stride 2 each cloud is matched into at half its stride (ScanCloud::dense): 4.2 -> 3.5 mm
  // at stride 4 there; at stride 2 a denser target changed nothing and cost half the time again.
  const int target_stride = stride > 2 ? stride / 2 : stride;
  std::vector<ScanCloud> clouds(n);
  tbb::parallel_for(size_t(0), n, [&](size_t k) {
    clouds[k] = make_cloud(model.scans[k], stride, opts.method == Method::Colored);
    if (target_stride < stride)
      clouds[k].dense = std::make_shared<const ScanCloud>(
          make_cloud(model.scans[k], target_stride, opts.method == Method::Colored));
  });
  for (const auto& c : clouds) rep.points += c.size();

  // Internal frame: the model's point centroid at the origin. A scan far from the rest (a wrong
  // depth unit, a stray pose) must not move it, nor the rotation scale, away from the others: both
  // come from the scans whose centroid lies within 10x the median distance of the scans'
  // centroids from their coordinate-wise median (every scan, unless one is that far).
  const std::vector<bool> central = central_scans(model, clouds);
  Vec3d centre = Vec3d::Zero();
  {
    double count = 0;
    for (size_t k = 0; k < n; ++k) {
      if (!central[k]) continue;
      const Mat4d T = model.scans[k].world_from_sensor();
      for (const Vec3d& p : clouds[k].p) centre += (T * p.homogeneous()).head<3>(), count += 1;
    }
    if (count > 0) centre /= count;
  }
  {
    double sum = 0, count = 0;
    for (size_t k = 0; k < n; ++k) {
      if (!central[k]) continue;
      const Mat4d T = translation(-centre) * model.scans[k].world_from_sensor();
      for (const Vec3d& p : clouds[k].p) sum += (T * p.homogeneous()).head<3>().squaredNorm(), count += 1;
    }
    prm.rotation_scale = count > 0 ? std::max(1e-3, std::sqrt(sum / count)) : 1.0;
  }
  std::vector<Mat4d> before(n), pose(n);
  std::vector<ShapeFrame> shape(n);
  std::vector<Aabb> boxes(n);
  for (size_t k = 0; k < n; ++k) {
    before[k] = translation(-centre) * model.scans[k].world_from_sensor();
    pose[k] = before[k];
    Vec3d c = Vec3d::Zero();
    for (const Vec3d& p : clouds[k].p) {
      const Vec3d q = (pose[k] * p.homogeneous()).head<3>();
      c += q;
      boxes[k].add(q);
    }
    if (!clouds[k].p.empty()) c /= double(clouds[k].size());
    double L2 = 0;
    for (const Vec3d& p : clouds[k].p) L2 += ((pose[k] * p.homogeneous()).head<3>() - c).squaredNorm();
    shape[k].c = c;
    shape[k].L = clouds[k].p.empty() ? 1.0 : std::max(1e-6, std::sqrt(L2 / clouds[k].size()));
  }

  // Overlapping pairs at the initial poses (and each scan's constraint shape).
  const double M = opts.max_correspondence_distance;
  std::vector<std::pair<size_t, size_t>> candidates;
  for (size_t a = 0; a < n; ++a)
    for (size_t b = a + 1; b < n; ++b) {
      if (boxes[a].empty() || boxes[b].empty()) continue;
      const bool apart = ((boxes[a].lo.array() - M) > boxes[b].hi.array()).any() ||
                         ((boxes[b].lo.array() - M) > boxes[a].hi.array()).any();
      if (!apart) candidates.emplace_back(a, b);
    }
  Progress progress("register", candidates.size() * 2 + static_cast<size_t>(opts.max_iterations));
  struct Edge {
    size_t a, b;
    std::vector<double> schedule;
  };
  struct Overlapping {  // a pair's shape terms and normal gaps, for the degeneracy check of the pairs kept
    Mat6 shape_a, shape_b;
    GapHistogram gaps;
  };
  std::vector<Overlapping> overlapping;
  std::vector<PairOverlap> ov;  // the same pairs, for select_pairs
  const auto overlapping_of = [&](size_t a, size_t b, size_t step, PairMetrics& m) {
    const bool full = step == 1;  // the shape terms only over every point
    const PairTerms ab = accumulate(clouds[a], pose[a], clouds[b], pose[b], M, prm, full ? &shape[a] : nullptr,
                                    full ? &shape[b] : nullptr, 0, step);
    const PairTerms ba = accumulate(clouds[b], pose[b], clouds[a], pose[a], M, prm, full ? &shape[b] : nullptr,
                                    full ? &shape[a] : nullptr, 0, step);
    m = metrics_of(ab, ba);
    Overlapping o{ab.shape_src + ba.shape_dst, ab.shape_dst + ba.shape_src, ab.gaps};
    o.gaps.add(ba.gaps);
    return o;
  };
  // With more scans than --max-neighbours keeps per scan, most overlapping pairs are left out
  // (780 of a ring of 40 scans, 302 kept), so the pairs are ranked on every 8th source point (the
  // overlap is a share of the points: as good an estimate for the ranking) and only the kept
  // pairs' shape terms are summed over every point. Fewer scans keep every pair: one full pass.
  const bool quick = opts.max_neighbours > 0 && n > static_cast<size_t>(opts.max_neighbours) + 1;
  for (const auto& [a, b] : candidates) {
    PairMetrics m;
    Overlapping o = overlapping_of(a, b, quick ? 8 : 1, m);
    progress.step();
    // The estimate on every 8th point is noisy near the threshold: half of it here, the
    // threshold itself on every point for the kept pairs below.
    if (m.overlap < (quick ? 0.5 : 1.0) * opts.min_overlap || m.overlap == 0) continue;
    overlapping.push_back(quick ? Overlapping{} : std::move(o));
    ov.push_back({a, b, m.overlap});
  }
  phase("the overlap test");
  // Many scans of one place overlap nearly all pairwise (a ring of 40 around a room: 780 pairs),
  // and the work grows with the pairs. Each scan keeps K = max_neighbours of its pairs, a pair
  // staying when either scan keeps it, so the work grows with the scans: its ceil(K/2) of largest
  // overlap and floor(K/2) spread evenly over the rest by overlap rank. The spread ones tie
  // distant parts of the model together; the K of largest overlap alone are all near neighbours,
  // and errors then add up along the chain (docs/REGISTER.md "Many scans").
  std::vector<bool> keep = select_pairs(n, ov, opts.max_neighbours);
  for (size_t i = 0; i < ov.size(); ++i) rep.pairs_left_out += !keep[i] && ov[i].overlap >= opts.min_overlap;
  if (quick) {
    for (size_t i = 0; i < ov.size(); ++i) {
      if (!keep[i]) continue;
      PairMetrics m;
      overlapping[i] = overlapping_of(ov[i].a, ov[i].b, 1, m);
      if (m.overlap < opts.min_overlap || m.overlap == 0) keep[i] = false;  // under the threshold after all
    }
    phase("the kept pairs' shape terms");
  }
  std::vector<Edge> edges;
  std::vector<Mat6> shape_sum(n, Mat6::Zero());
  std::vector<GapHistogram> gaps(n);  // per scan: |n_a - n_b|^2 over its shape correspondences
  for (size_t i = 0; i < overlapping.size(); ++i) {
    if (!keep[i]) continue;
    const Overlapping& o = overlapping[i];
    const size_t a = ov[i].a, b = ov[i].b;
    const double floor_d = 2 * std::hypot(clouds[a].median_sigma, clouds[b].median_sigma);
    edges.push_back({a, b, distance_schedule(prm, floor_d)});
    shape_sum[a] += o.shape_a;
    shape_sum[b] += o.shape_b;
    for (size_t k : {a, b}) gaps[k].add(o.gaps);
  }
  rep.max_neighbours = opts.max_neighbours;
  if (edges.empty()) {
    // Say when the points were there but unusable (holes everywhere: heavy dropout), not absent.
    size_t on_edge = 0;
    for (const ScanCloud& c : clouds) on_edge += size_t(std::count(c.boundary.begin(), c.boundary.end(), uint8_t{1}));
    const double edge_share = rep.points ? double(on_edge) / double(rep.points) : 0;
    // The depth-jump and second-surface tests scale with the declared range noise: data noisier
    // than it (a range_noise of 0 on a real sensor) put every point on an edge.
    const RangeNoise& noise = model.scans[opts.fix_scan].noise;
    return finish(fmt::format("nothing to refine: no two scans overlap (less than {:.0f} % of points within {} m){}",
                              100 * opts.min_overlap, M,
                              edge_share > 0.5 ? fmt::format("; {:.0f} % of the points lie on a boundary, crease or second "
                                                             "surface and are not matched (next to holes: dropout? or the "
                                                             "ranges noisier than their range_noise, sigma0 {:g} m, sigma1 {:g})",
                                                             100 * edge_share, noise.sigma0, noise.sigma1)
                                               : ""));
  }

  // The anchor's connected component is refined; other scans keep their pose.
  std::vector<bool> fixed(n, true);
  {
    std::vector<size_t> stack{opts.fix_scan};
    std::vector<bool> seen(n, false);
    seen[opts.fix_scan] = true;
    while (!stack.empty()) {
      const size_t k = stack.back();
      stack.pop_back();
      for (const Edge& e : edges)
        for (const auto& [x, y] : {std::pair{e.a, e.b}, std::pair{e.b, e.a}})
          if (x == k && !seen[y]) seen[y] = true, fixed[y] = false, stack.push_back(y);
    }
  }
  if (clouds[opts.fix_scan].p.empty())
    return finish(fmt::format("nothing to refine: the fixed scan {} has no valid depth sample to register to (choose "
                              "another with --fix-scan)", opts.fix_scan));
  if (std::none_of(fixed.begin(), fixed.end(), [](bool f) { return !f; }))
    return finish(fmt::format("nothing to refine: no scan overlaps the fixed scan {}", opts.fix_scan));
  // Scans outside the anchor's component keep their pose: said, not only marked in the table.
  std::vector<std::string> left;
  for (size_t k = 0; k < n; ++k)
    if (fixed[k] && k != opts.fix_scan) left.push_back(fmt::format("{} ({})", k, model.scans[k].name));
  if (!left.empty())
    spdlog::warn("register: {} overlap{} neither the fixed scan {} nor a scan that does: {} kept unchanged{}",
                 left.size() == 1 ? "scan " + left.front() : fmt::format("{} scans", left.size()), left.size() == 1 ? "s" : "",
                 opts.fix_scan, left.size() == 1 ? "its pose is" : "their poses are",
                 left.size() == 1 ? "" : fmt::format(" (the first: scan {})", left.front()));
  std::erase_if(edges, [&](const Edge& e) { return fixed[e.a] && fixed[e.b]; });

  // Degeneracy (docs/REGISTER.md): per scan, its overlap's point-to-plane shape matrix. Noise in the
  // normals alone lifts a plane's free directions to sigma_n^2 per correspondence, where sigma_n
  // (per tangent axis) comes from the pairs themselves: |n_a - n_b|^2 is then exponential with
  // mean 4 sigma_n^2, median 4 ln 2 sigma_n^2 (the median: robust to normals across creases).
  // For a plane both lambda_min and the floor grow with the normals' noise, but a constrained
  // scene's lambda_min does not, so its noise ratio falls as the noise grows: the noise ratio
  // decides only where the eigenvalue ratio is plane-like too (< degenerate_noise_eigen). The
  // anchor is checked too: the others' poses are relative to it.
  // A scan far off its pose overlaps the others only where a plane of it happens to meet theirs (the
  // synth room at 10 degrees / 20 cm, with the default 0.1 m): the message says what to try.
  const std::string far_off = fmt::format("; or its poses are off by more than --max-correspondence-distance ({:g} m) "
                                          "and the overlap found is only a part: try a larger one",
                                          opts.max_correspondence_distance);
  for (size_t k = 0; k < n; ++k) {
    rep.scans[k].eigen_ratio = eigen_ratio(shape_sum[k]);
    const double sigma_n2 = gaps[k].median() / (4 * std::log(2.0));
    rep.scans[k].noise_ratio = noise_ratio(shape_sum[k], sigma_n2 * double(gaps[k].total()));
    if (fixed[k] && k != opts.fix_scan) continue;  // not connected to the anchor: kept as it is
    if (rep.scans[k].eigen_ratio < opts.degenerate_ratio)
      return finish(fmt::format("nothing to refine: scan {} ({}) leaves a degree of freedom unconstrained (its overlap "
                                "looks like a plane: eigenvalue ratio {:.2g} < {:.2g}){}",
                                k, model.scans[k].name, rep.scans[k].eigen_ratio, opts.degenerate_ratio, far_off));
    if (rep.scans[k].noise_ratio < opts.degenerate_noise_ratio && rep.scans[k].eigen_ratio < opts.degenerate_noise_eigen)
      return finish(fmt::format("nothing to refine: scan {} ({}) leaves a degree of freedom unconstrained (its overlap "
                                "looks like a plane: its weakest direction is held {:.2f} times as much as normal "
                                "noise alone would, < {:.2f}){}",
                                k, model.scans[k].name, rep.scans[k].noise_ratio, opts.degenerate_noise_ratio, far_off));
  }

  // Pairwise ICP (a moves onto b), then the pose graph over the results, then the joint step.
  // When the joint step moves a scan beyond the correspondence gate from the pose graph's
  // solution, the pairwise results were not where the joint minimum is: from a large input error
  // (7 degrees / 15 cm on the synth room) some pairs stop short, the pose graph leaves a scan
  // 170 mm off and the joint step brings it home. One more round from the joint solution tells
  // that apart from a scan the overlap does not hold (a surface of revolution, which moves again).
  std::vector<PairReport> pairs(edges.size());
  std::vector<Mat4d> graph_pose;
  int joint = 0;
  double last_step = 0, finest = 0;
  for (const Edge& e : edges) finest = std::max(finest, e.schedule.back());
  size_t wandered = n;
  for (int round = 0; round < 2; ++round) {
    if (round > 0) {
      spdlog::debug("the joint step moved scan {} by {:.4g} m from the pose graph's solution: again from its solution",
                    wandered, rep.joint_moved_m);
      rep.rounds = round + 1;
      rep.first_round_scan = wandered;
      rep.first_round_moved_m = rep.joint_moved_m;
      progress.add_to_total(edges.size() + static_cast<size_t>(opts.max_iterations));
    }
    std::vector<GraphEdge> graph(edges.size());
    for (size_t i = 0; i < edges.size(); ++i) {
      const Edge& e = edges[i];
      const PairIcpResult r = pair_icp(clouds[e.a], pose[e.a], clouds[e.b], pose[e.b], e.schedule, prm);
      graph[i].a = e.a;
      graph[i].b = e.b;
      graph[i].delta = matrix_to_twist(r.T_a * pose[e.a].inverse());
      graph[i].information = r.information;
      pairs[i].a = e.a;
      pairs[i].b = e.b;
      pairs[i].iterations = r.iterations;
      pairs[i].distance = e.schedule.back();
      progress.step();
    }
    if (round == 0)
      for (size_t i = edges.size(); i < candidates.size(); ++i) progress.step();
    phase("pairwise ICP");
    const std::vector<Vec6> xi = solve_pose_graph(n, graph, fixed);
    for (size_t k = 0; k < n; ++k)
      if (!fixed[k]) pose[k] = twist_to_matrix(xi[k]) * pose[k];

    // Joint refinement over all pairs at the finest distance.
    graph_pose = pose;
    joint = 0;
    StallGuard stall;  // as in pair_icp
    std::vector<Mat4d> best_pose = pose;
    rep.joint_stalled = false;
    rep.joint_best_iteration = 0;
    // The joint cost at the current poses, and its system when asked.
    auto joint_cost = [&](JointSystem* sys) {
      double cost = 0;
      for (const Edge& e : edges) {
        const double d = e.schedule.back();
        PairTerms ab = accumulate(clouds[e.a], pose[e.a], clouds[e.b], pose[e.b], d, prm);
        PairTerms ba = accumulate(clouds[e.b], pose[e.b], clouds[e.a], pose[e.a], d, prm);
        cost += ab.cost + ba.cost;
        if (sys) {
          sys->add(e.a, e.b, ab);
          sys->add(e.b, e.a, ba);
        }
      }
      return cost;
    };
    std::vector<double> steps;  // the largest move of each joint iteration
    for (; joint < opts.max_iterations; ++joint) {
      JointSystem sys(n);
      const double cost = joint_cost(&sys);
      if (stall.improved(cost)) {
        best_pose = pose;
        rep.joint_best_iteration = joint;
      } else if (stall.stalled()) {
        pose = best_pose;
        rep.joint_stalled = true;
        break;
      }
      const std::vector<Vec6> step = sys.solve(fixed, prm);
      double biggest = 0;
      for (size_t k = 0; k < n; ++k) {
        if (fixed[k] || !step[k].allFinite()) continue;
        pose[k] = twist_to_matrix(step[k]) * pose[k];
        biggest = std::max({biggest, step[k].head<3>().norm(), step[k].tail<3>().norm()});
      }
      progress.step();
      spdlog::debug("joint iteration {}: cost {:.9g} before it, largest step {:.3g} (rad or m)", joint + 1, cost, biggest);
      last_step = biggest;
      steps.push_back(biggest);
      if (biggest < prm.convergence) {
        ++joint;
        break;
      }
    }
    // Out of iterations while still moving: the last step was never weighed, so keep it only if
    // it lowered the cost (else the poses go back to the lowest cost, as a stall does). A converged
    // loop keeps its last poses unweighed: its cost is summed over other correspondences than the
    // best's (the dropout test's poses are nearer the truth kept than sent back).
    // joint_best_iteration counts the moves in the poses kept.
    if (!rep.joint_stalled && joint > 0) {
      if (last_step < prm.convergence || stall.improved(joint_cost(nullptr))) {
        rep.joint_best_iteration = joint;
      } else {
        pose = best_pose;
        rep.joint_stalled = true;
      }
    }
    // The last move of the poses kept (none for the pose graph's solution), not of a move undone.
    if (rep.joint_stalled) last_step = rep.joint_best_iteration > 0 ? steps[static_cast<size_t>(rep.joint_best_iteration - 1)] : 0.0;
    phase("the joint step");
    // How far the joint step moved each scan from the pose graph's solution, as the largest
    // displacement of its points: a refinement stays well inside the correspondence gate (rooms and
    // captures 0.02-0.2 of it, a slide along one face 0.3-0.45); a scan that left it was not held by
    // the overlap and wandered (a surface of revolution turning about its axis: 3.8).
    wandered = n;
    rep.joint_moved_m = 0;
    for (size_t k = 0; k < n; ++k) {
      if (fixed[k]) continue;
      const Vec6 d = matrix_to_twist(pose[k] * graph_pose[k].inverse());
      const double moved = d.head<3>().norm() * prm.rotation_scale + d.tail<3>().norm();
      if (moved > rep.joint_moved_m) rep.joint_moved_m = moved, wandered = k;
    }
    spdlog::debug("joint step moved points up to {:.4g} m from the pose graph's solution (finest gate {:.4g} m)",
                  rep.joint_moved_m, finest);
    if (!(wandered < n && rep.joint_moved_m > opts.wandered_gate * finest)) break;
  }
  progress.finish();
  rep.joint_iterations = joint;
  rep.joint_converged = last_step < prm.convergence;
  rep.joint_last_step = last_step;
  // Uncertainty (docs/REGISTER.md "Uncertainty"): the cluster-robust sandwich covariance at the
  // final poses. The residuals of neighbouring points are correlated (their smoothing windows
  // share samples) and both directions of a pair reuse the same samples, so H^-1 alone would be
  // off by the stride-dependent overlap; summing the scores per world cell of 15 sample pitches
  // (three windows) before their outer product accounts for both, and uses the actual residuals
  // instead of the noise model.
  std::vector<float> pitch;  // per scan: the median sample pitch (m)
  for (const ScanCloud& c : clouds)
    if (!c.spacing.empty()) pitch.push_back(median(c.spacing) / float(std::max(1, rep.stride)));
  const double cell = 15.0 * double(median(pitch));
  // Every pair's terms at the final poses, both directions: for the covariance and the report.
  std::vector<std::pair<PairTerms, PairTerms>> final_terms;
  final_terms.reserve(edges.size());
  for (const Edge& e : edges) {
    const double d = e.schedule.back();
    final_terms.emplace_back(accumulate(clouds[e.a], pose[e.a], clouds[e.b], pose[e.b], d, prm, nullptr, nullptr, cell),
                             accumulate(clouds[e.b], pose[e.b], clouds[e.a], pose[e.a], d, prm, nullptr, nullptr, cell));
  }
  if (joint > 0 && cell > 0) {
    JointSystem cov_sys(n);
    for (size_t i = 0; i < edges.size(); ++i) {
      const Edge& e = edges[i];
      cov_sys.add(e.a, e.b, final_terms[i].first);
      cov_sys.add_scores(e.a, e.b, final_terms[i].first);
      cov_sys.add(e.b, e.a, final_terms[i].second);
      cov_sys.add_scores(e.b, e.a, final_terms[i].second);
    }
    const std::vector<Mat6> cov = cov_sys.covariance(fixed);
    for (size_t k = 0; k < n; ++k) {
      if (fixed[k]) continue;
      const Mat6& C = cov[k];
      const Vec3d o = pose[k].block<3, 1>(0, 3);  // sensor origin; the twist is about the frame's origin
      Eigen::Matrix<double, 3, 6> J;
      J.leftCols<3>() << 0, o.z(), -o.y(), -o.z(), 0, o.x(), o.y(), -o.x(), 0;  // -[o]x: d(o) = omega x o + t
      J.rightCols<3>() = Mat3d::Identity();
      rep.scans[k].sigma_deg = std::sqrt(std::max(0.0, C.topLeftCorner<3, 3>().trace())) * 180 / M_PI;
      rep.scans[k].sigma_m = std::sqrt(std::max(0.0, (J * C * J.transpose()).trace()));
    }
  }

  phase("the covariance");
  // Before / after, at each pair's finest distance.
  double loss_b = 0, loss_a = 0;
  size_t src_b = 0, src_a = 0;
  for (size_t i = 0; i < edges.size(); ++i) {
    const Edge& e = edges[i];
    const double d = e.schedule.back();
    const PairMetrics mb = metrics_of(accumulate(clouds[e.a], before[e.a], clouds[e.b], before[e.b], d, prm),
                                      accumulate(clouds[e.b], before[e.b], clouds[e.a], before[e.a], d, prm));
    const PairMetrics ma = metrics_of(final_terms[i].first, final_terms[i].second);
    pairs[i].overlap_before = mb.overlap;
    pairs[i].overlap_after = ma.overlap;
    pairs[i].rms_before = mb.rms;
    pairs[i].rms_after = ma.rms;
    loss_b += mb.loss, src_b += mb.sources;
    loss_a += ma.loss, src_a += ma.sources;
  }
  phase("the before / after metrics");
  rep.pairs = pairs;
  rep.loss_before = src_b ? loss_b / src_b : 0;
  rep.loss_after = src_a ? loss_a / src_a : 0;
  for (size_t k = 0; k < n; ++k) {
    if (fixed[k]) continue;
    const Mat4d d = pose[k] * before[k].inverse();
    rep.scans[k].rotation_deg = rotation_deg(d.block<3, 3>(0, 0));
    rep.scans[k].translation_m = (pose[k].block<3, 1>(0, 3) - before[k].block<3, 1>(0, 3)).norm();
    rep.scans[k].refined = true;
  }
  for (const Mat4d& p : pose)
    if (!p.allFinite()) return finish("refinement failed: a pose became non-finite; poses unchanged");
  if (!(rep.loss_after < rep.loss_before))
    return finish(fmt::format("nothing to refine: the refinement did not lower the residual (mean loss {:.4f} -> {:.4f}); "
                              "poses unchanged",
                              rep.loss_before, rep.loss_after));
  if (wandered < n && rep.joint_moved_m > opts.wandered_gate * finest)
    return finish(fmt::format("nothing to refine: the joint refinement moved scan {} by {:.1f} mm from the pose graph's "
                              "solution, beyond the {:.1f} mm correspondence gate: the overlap does not hold the poses "
                              "(a surface of revolution, a slide); poses unchanged",
                              wandered, 1e3 * rep.joint_moved_m, 1e3 * opts.wandered_gate * finest));
  // A lower loss can still be a wrong minimum: on a surface of revolution a scan can turn about
  // the axis until it rests on another part of the object, and pairs that overlapped at the input
  // then lose their overlap (rooms and captures keep 97 % of it or more; docs/REGISTER.md).
  if (const auto i = diverged_pair(rep.pairs, opts.diverged_overlap)) {
    const PairReport& pr = rep.pairs[*i];
    return finish(fmt::format("nothing to refine: the refinement diverged (scans {} and {} overlapped {:.0f} % at "
                              "the input poses and {:.0f} % after it); poses unchanged",
                              pr.a, pr.b, 100 * pr.overlap_before, 100 * pr.overlap_after));
  }

  for (size_t k = 0; k < n; ++k) {
    if (fixed[k]) continue;
    TexelImage& s = model.scans[k];
    s.extra[kBeforeKey] = matrix_to_json(s.world_from_color);
    s.world_from_color = translation(centre) * pose[k] * s.color_from_depth.inverse();
    // Re-orthonormalise against round-off.
    const Eigen::Quaterniond q(Mat3d(s.world_from_color.block<3, 3>(0, 0)));
    s.world_from_color.block<3, 3>(0, 0) = q.normalized().toRotationMatrix();
    s.world_from_color.row(3) << 0, 0, 0, 1;
  }
  model.finalize();
  return finish("");
}

namespace {

// The pose errors against the true_poses.json beside the dataset's transforms.json (model.root: the
// dataset may be named by its folder or by that file) when it names the same scans in the same order
// (`texel synth` datasets), relative to the fixed scan, before and after. A file that does not
// match or parse is reported and skipped: it is only a check.
void compare_with_truth(const std::vector<Mat4d>& before, const TexelModel& model, RegisterReport& r) {
  const std::filesystem::path file = model.root / "true_poses.json";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec) || r.fix_scan >= model.scans.size()) return;
  std::vector<Mat4d> truth;
  try {
    truth = load_true_pose_matrices(file, model);
  } catch (const Error& e) {  // names the file already
    spdlog::warn("{}; the poses are not compared with the truth", e.what());
    return;
  } catch (const std::exception& e) {
    spdlog::warn("{}: not used, the poses are not compared with the truth ({})", file.string(), e.what());
    return;
  }
  const size_t f = r.fix_scan;
  auto error = [&](const std::vector<Mat4d>& pose, size_t k) {
    const Mat4d d = (truth[f].inverse() * truth[k]).inverse() * (pose[f].inverse() * pose[k]);
    return std::pair{rotation_deg(d.block<3, 3>(0, 0)), d.block<3, 1>(0, 3).norm()};
  };
  // Errors are relative to the fixed scan, so a fixed scan that is itself off its true pose takes
  // the whole model with it, away from the truth's frame (and the test views).
  auto absolute = [&](size_t k) {
    const Mat4d d = truth[k].inverse() * before[k];
    return std::pair{rotation_deg(d.block<3, 3>(0, 0)), d.block<3, 1>(0, 3).norm()};
  };
  // Exact up to double rounding, which grows with the distance from the origin (2e-9 m at 1e7 m).
  auto off = [&](size_t k) {
    const auto [deg, m] = absolute(k);
    // acos near 1 turns one ulp of the trace into 1.2e-6 degrees: 1e-5 is rounding, too.
    return deg > 1e-5 || m > std::max(1e-9, 1e-12 * truth[k].block<3, 1>(0, 3).norm());
  };
  if (off(f)) {
    const auto [deg, m] = absolute(f);
    std::string exact;
    for (size_t k = 0; k < before.size() && exact.empty(); ++k)
      if (!off(k)) exact = fmt::format(" (scan {} is)", k);
    spdlog::warn("register: the fixed scan {} is {:.3f} deg {:.1f} mm off its true pose ({}): the model keeps that "
                 "offset from the truth's frame and its test views; fix a scan without pose error{}",
                 f, deg, 1e3 * m, file.string(), exact);
  }
  std::vector<Mat4d> after;
  for (const TexelImage& s : model.scans) after.push_back(s.world_from_color);
  for (size_t k = 0; k < model.scans.size() && k < r.scans.size(); ++k) {
    ScanReport& s = r.scans[k];
    std::tie(s.truth_before_deg, s.truth_before_m) = error(before, k);
    std::tie(s.truth_after_deg, s.truth_after_m) = error(after, k);
  }
  r.has_truth = true;
}

}  // namespace

namespace {

namespace fs = std::filesystem;

// A native input whose files all lie in its folder keeps them: they are copied as they are (a
// 16-bit PNG depth stays that file, bit for bit) and only its transforms.json is rewritten, with
// the new poses. Returns false (nothing written) for any other input, which is converted.
bool write_beside_native(const fs::path& in, const fs::path& out, const TexelModel& model,
                         const std::function<void()>& before_commit) {
  std::error_code ec;
  fs::path dir = fs::is_directory(in, ec) ? in : in.parent_path();
  if (dir.empty()) dir = ".";
  const fs::path file = dir / "transforms.json";
  if (!fs::is_regular_file(file, ec) || (!fs::is_directory(in, ec) && in.filename() != "transforms.json")) return false;
  // Paths as written, not through links: a folder linked inside the dataset (images -> images_2)
  // is copied under the name transforms.json uses, with the linked files' contents.
  const fs::path root = fs::absolute(dir, ec).lexically_normal();
  if (ec) return false;
  json top = parse_json_text(read_file(file), file);
  if (!top.contains("frames") || !top.at("frames").is_array() || top.at("frames").size() != model.scans.size())
    return false;
  // The copied JSON names its files as the input did, so every name must be relative and inside
  // the folder (an absolute or "../" path would still point into the input).
  const auto names_inside = [](const json& level) {
    if (!level.is_object()) return true;
    for (const char* key : {"file_path", "depth_file_path", "mask_path"}) {
      if (!level.contains(key)) continue;
      if (!level.at(key).is_string()) return false;
      const fs::path p = fs::path(level.at(key).get<std::string>()).lexically_normal();
      if (p.empty() || p.is_absolute() || *p.begin() == "..") return false;
    }
    return true;
  };
  const auto all_inside = [&](const json& j) {
    if (!names_inside(j)) return false;
    if (j.contains("frames") && j.at("frames").is_array())
      for (const json& f : j.at("frames"))
        if (!names_inside(f)) return false;
    return true;
  };
  if (!all_inside(top)) return false;
  if (fs::is_regular_file(dir / "transforms_test.json", ec) &&
      !all_inside(parse_json_text(read_file(dir / "transforms_test.json"), dir / "transforms_test.json")))
    return false;
  std::vector<fs::path> files;  // relative to root
  auto inside = [&](const fs::path& p) {
    if (p.empty()) return true;
    const fs::path rel = fs::absolute(p, ec).lexically_normal().lexically_relative(root);
    if (ec || rel.empty() || *rel.begin() == "..") return false;
    files.push_back(rel);
    return true;
  };
  for (const TexelImage& s : model.scans)
    if (!inside(s.color_path) || !inside(s.depth_path) || !inside(s.mask_path)) return false;
  for (const CameraView& v : model.test_views)
    if (!inside(v.color_path) || !inside(v.depth_path) || !inside(v.mask_path)) return false;
  // The dataset's other files: its test views and synth's true poses (not whatever else lies there).
  for (const char* name : {"transforms_test.json", "true_poses.json"})
    if (fs::is_regular_file(root / name, ec)) files.emplace_back(name);
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());

  json& frames = top.at("frames");
  for (size_t k = 0; k < model.scans.size(); ++k) {
    frames[k]["transform_matrix"] = matrix_to_json(model.scans[k].world_from_color);
    frames[k][kBeforeKey] = model.scans[k].extra.at(kBeforeKey);
  }
  top["texel_register"] = model.metadata.at("texel_register");
  top["texel_version"] = TEXEL_VERSION;
  AtomicDir staged(out);
  Progress progress("write", files.size());
  for (const fs::path& rel : files) {
    const fs::path to = staged.path() / rel;
    fs::create_directories(to.parent_path(), ec);
    fs::copy_file(root / rel, to, fs::copy_options::overwrite_existing, ec);
    if (ec) failf(out, "cannot write {} (a copy of {}): {}", rel.string(), (root / rel).string(), ec.message());
    progress.step();
  }
  write_file_atomic(staged.path() / "transforms.json", dataset_json_text(top, out / "transforms.json"));
  if (before_commit) before_commit();
  staged.commit();
  return true;
}

}  // namespace

RegisterReport register_dataset(const std::filesystem::path& in, const std::filesystem::path& out,
                                const RegisterOptions& opts,
                                const std::function<void(const RegisterReport&)>& before_commit) {
  TexelModel model = load_dataset(in);
  check_output_folder_not_input(model, out);  // before the work, not only at the write
  std::vector<Mat4d> before;
  for (const TexelImage& s : model.scans) before.push_back(s.world_from_color);
  RegisterReport r = register_model(model, opts);
  compare_with_truth(before, model, r);
  model.metadata["texel_register"] = {{"method", r.method}, {"fix_scan", r.fix_scan}, {"refined", r.refined},
                                      {"message", r.message}};
  // The written dataset: every frame keeps the pose it came in with (the fixed scan's, and all of
  // them when the refinement was refused, which register_model leaves untouched).
  for (size_t k = 0; k < model.scans.size(); ++k) model.scans[k].extra[kBeforeKey] = matrix_to_json(before[k]);
  const auto commit = [&] {
    if (before_commit) before_commit(r);
  };
  if (!write_beside_native(in, out, model, commit)) write_native_dataset(model, out, commit);
  return r;
}

json report_json(const RegisterReport& r) {
  json j;
  j["refined"] = r.refined;
  j["message"] = r.message;
  j["method"] = r.method;
  j["fix_scan"] = r.fix_scan;
  j["stride"] = r.stride;
  j["points"] = r.points;
  j["max_neighbours"] = r.max_neighbours;
  j["pairs_left_out"] = r.pairs_left_out;
  j["rounds"] = r.rounds;
  j["first_round_moved"] =
      r.rounds > 1 ? json{{"scan", r.first_round_scan}, {"moved_m", r.first_round_moved_m}} : json(nullptr);
  j["loss_before"] = r.loss_before;
  j["loss_after"] = r.loss_after;
  j["joint_iterations"] = r.joint_iterations;
  j["joint_converged"] = r.joint_converged;
  j["joint_last_step"] = r.joint_last_step;
  j["joint_stalled"] = r.joint_stalled;
  j["joint_best_iteration"] = r.joint_best_iteration;
  j["joint_moved_m"] = r.joint_moved_m;
  j["seconds"] = r.seconds;
  j["pairs"] = json::array();
  for (const auto& p : r.pairs)
    j["pairs"].push_back({{"a", p.a},
                          {"b", p.b},
                          {"overlap_before", p.overlap_before},
                          {"overlap_after", p.overlap_after},
                          {"rms_before_m", p.rms_before},
                          {"rms_after_m", p.rms_after},
                          {"distance_m", p.distance},
                          {"iterations", p.iterations}});
  j["scans"] = json::array();
  for (const auto& s : r.scans)
    j["scans"].push_back({{"index", s.index},
                          {"name", s.name},
                          {"fixed", s.fixed},
                          {"refined", s.refined},
                          {"truth_error", r.has_truth ? json{{"before_deg", s.truth_before_deg},
                                                             {"before_m", s.truth_before_m},
                                                             {"after_deg", s.truth_after_deg},
                                                             {"after_m", s.truth_after_m}}
                                                      : json(nullptr)},
                          {"rotation_deg", s.rotation_deg},
                          {"translation_m", s.translation_m},
                          {"eigen_ratio", s.eigen_ratio},
                          {"noise_ratio", std::isfinite(s.noise_ratio) ? json(s.noise_ratio) : json(nullptr)},
                          {"sigma_deg", s.sigma_deg},
                          {"sigma_m", s.sigma_m}});
  return j;
}

std::string format_report(const RegisterReport& r) {
  const std::string pairs = !r.pairs.empty() && r.pairs_left_out > 0
                                ? fmt::format("{} ({} more overlapping left out by --max-neighbours {})",
                                              counted(r.pairs.size(), "pair"), r.pairs_left_out, r.max_neighbours)
                                : counted(r.pairs.size(), "pair");
  std::string s = fmt::format("register: {}, {}, method {}, fixed scan {}, stride {} ({} points), {:.2f} s\n",
                              counted(r.scans.size(), "scan"), pairs, r.method, r.fix_scan, r.stride, r.points, r.seconds);
  if (!r.message.empty()) s += r.message + "\n";
  // Rejected refinements still show what they would have done, marked as not applied.
  const char* mark = r.refined ? "" : "*";
  if (!r.pairs.empty()) {
    s += fmt::format("pair      overlap before -> after{0}  rms before -> after{0} (mm)  at (mm)\n", mark[0] ? "*" : " ");
    for (const auto& p : r.pairs)
      s += fmt::format("{:>3}-{:<3}   {:>6.3f} -> {:<6.3f}          {:>7.2f} -> {:<7.2f}          {:.1f}\n", p.a, p.b,
                       p.overlap_before, p.overlap_after, 1e3 * p.rms_before, 1e3 * p.rms_after, 1e3 * p.distance);
  }
  s += "scan  name                  correction (deg)  (mm)    1-sigma (deg)  (mm)\n";
  for (const auto& c : r.scans) {
    s += fmt::format("{:>4}  {:<20}  {:>10.4f}  {:>10.2f}", c.index, c.name, c.rotation_deg, 1e3 * c.translation_m);
    // Below the printed resolution a 1-sigma is shown as such, not as an exact 0.
    const auto fixed_or_below = [](double v, int digits) {
      const double unit = std::pow(10.0, -digits);
      return v > 0 && v < 0.5 * unit ? fmt::format("<{:.{}f}", unit, digits) : fmt::format("{:.{}f}", v, digits);
    };
    if (c.refined) s += fmt::format("    {:>9}  {:>6}", fixed_or_below(c.sigma_deg, 4), fixed_or_below(1e3 * c.sigma_m, 2));
    s += c.fixed ? "  (fixed)\n" : (c.refined ? "\n" : "  (unchanged)\n");
  }
  if (!r.pairs.empty())
    s += fmt::format("mean loss {:.4f} -> {:.4f}{}, {} joint iterations{}\n", r.loss_before, r.loss_after, mark,
                     r.joint_iterations,
                     r.rounds > 1 ? fmt::format(" in the second of 2 rounds (the first round's joint step moved scan {} by "
                                                "{:.1f} mm from the pose graph's solution, beyond the correspondence gate)",
                                                r.first_round_scan, 1e3 * r.first_round_moved_m)
                                  : "");
  if (r.has_truth) {
    double bd = 0, bm = 0, ad = 0, am = 0;
    for (const auto& c : r.scans) {
      bd = std::max(bd, c.truth_before_deg), bm = std::max(bm, c.truth_before_m);
      ad = std::max(ad, c.truth_after_deg), am = std::max(am, c.truth_after_m);
    }
    s += fmt::format("against true_poses.json (relative to the fixed scan): worst {:.4f} deg {:.2f} mm before, "
                     "{:.4f} deg {:.2f} mm after\n",
                     bd, 1e3 * bm, ad, 1e3 * am);
  }
  if (!r.refined && !r.pairs.empty()) s += "* what the refinement reached; not applied, the poses are unchanged\n";
  if (r.refined && r.joint_stalled)
    s += fmt::format("note: the joint step's cost stopped falling, and its poses went back to those of its lowest cost: "
                     "{}\n", r.joint_best_iteration == 0 ? std::string("the pose graph's solution")
                                                          : fmt::format("after {} of its iterations", r.joint_best_iteration));
  // A last move far inside every scan's 1-sigma cannot have carried a pose beyond it (7-Scenes:
  // 0.02 mm per iteration against 3 mm); a drift of a fifth of it can (the one-face box: 0.6 mm).
  // The move is the larger of a rotation (rad) and a translation (m): it is held to the smaller
  // 1-sigma of the two kinds. A 1-sigma that is not there (0, NaN: a covariance that failed) keeps
  // the warning.
  double smallest_sigma = std::numeric_limits<double>::infinity();
  for (const ScanReport& c : r.scans)
    for (const double sigma : {c.sigma_m, c.sigma_deg * M_PI / 180})
      if (c.refined) smallest_sigma = std::isfinite(sigma) && sigma > 0 ? std::min(smallest_sigma, sigma) : 0.0;
  const bool inside_sigma = std::isfinite(smallest_sigma) && r.joint_last_step < 0.05 * smallest_sigma;
  // Poses that went back to the pose graph's solution did not slide in the joint step (in a second
  // round that solution started from the first round's joint step, which may have).
  const bool undone = r.joint_stalled && r.joint_best_iteration == 0 && r.rounds == 1;
  if (r.refined && !r.joint_converged && !inside_sigma && !undone)
    s += fmt::format("warning: the joint step had not converged after {} iterations (still moving {:.2g} m or rad per "
                     "iteration): more --max-iterations may settle it; if not, the overlap leaves a direction weakly "
                     "constrained, and the poses may have slid along it further than their 1-sigma says\n",
                     r.joint_iterations, r.joint_last_step);
  return s;
}

}  // namespace texel::reg
