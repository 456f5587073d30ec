#include "texel/render/scan_select.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>

#include "texel/model/lod.h"
#include "texel/model/reliability.h"
#include "texel/render/renderer.h"
#include "texel/render/view_math.h"

namespace texel::render {

namespace {

constexpr double kPi = 3.14159265358979323846;

// The view frustum as half-spaces a . p_cam + d >= 0 in camera axes (x right, y up, -z ahead),
// widened by `margin` pixels on each side.
struct Frustum {
  Eigen::Vector4d planes[5];
  Frustum(const Intrinsics& k, double margin, double near) {
    const double l = -margin, r = k.w + margin, t = -margin, b = k.h + margin;
    planes[0] = {k.fx, 0, -(k.cx - l), 0};   // pixel x >= l
    planes[1] = {-k.fx, 0, (k.cx - r), 0};   // pixel x <= r
    planes[2] = {0, -k.fy, -(k.cy - t), 0};  // pixel y >= t
    planes[3] = {0, k.fy, (k.cy - b), 0};    // pixel y <= b
    planes[4] = {0, 0, -1, -near};           // in front of the near plane
  }
  bool contains(const Vec3d& p) const {
    for (const auto& pl : planes)
      if (pl.head<3>().dot(p) + pl[3] < 0) return false;
    return true;
  }
  // False only when all corners of the box (camera axes) lie outside one plane.
  bool may_intersect(const std::array<Vec3d, 8>& corners) const {
    for (const auto& pl : planes) {
      bool all_out = true;
      for (const Vec3d& c : corners)
        if (pl.head<3>().dot(c) + pl[3] >= 0) {
          all_out = false;
          break;
        }
      if (all_out) return false;
    }
    return true;
  }
};

// The corners of a world box in camera axes.
std::array<Vec3d, 8> box_corners(const Vec3d& lo, const Vec3d& hi, const Mat4d& cam_from_world) {
  std::array<Vec3d, 8> corners;
  for (int j = 0; j < 8; ++j) {
    const Vec3d p((j & 1) ? hi.x() : lo.x(), (j & 2) ? hi.y() : lo.y(), (j & 4) ? hi.z() : lo.z());
    corners[static_cast<size_t>(j)] = (cam_from_world * p.homogeneous()).head<3>();
  }
  return corners;
}

}  // namespace

// The angle a cell at (u, v) spans: the grid's pitch, or for an xyz grid (a structured scan whose
// pitch need not be uniform nor equal along rows and columns) the larger of the angles to the next
// sample along the row and the column there, when they have returns.
static double cell_angle(const TexelImage& s, int u, int v) {
  if (s.grid.model != DepthModel::Xyz) return s.theta;
  const Vec3d a = s.unit_ray(u, v);
  double widest = 0;
  if (u + 1 < s.grid.w && s.valid(u + 1, v)) widest = std::max(widest, (s.unit_ray(u + 1, v) - a).norm());
  if (v + 1 < s.grid.h && s.valid(u, v + 1)) widest = std::max(widest, (s.unit_ray(u, v + 1) - a).norm());
  return widest > 0 ? widest : s.theta;
}

// The angle half a cell's move outward may turn a sample's ray by, at most (model/boundary.h): the
// grid's pitch, or for an xyz grid the widest angle to a neighbour with a return (its moved ray is
// extrapolated from the neighbour opposite the move, gpu_scans.cpp).
static double move_angle(const TexelImage& s, int u, int v) {
  if (s.grid.model != DepthModel::Xyz) return s.theta;
  const Vec3d a = s.unit_ray(u, v);
  double widest = 0;
  const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
  for (int k = 0; k < 4; ++k) {
    const int nu = u + du[k], nv = v + dv[k];
    if (nu >= 0 && nv >= 0 && nu < s.grid.w && nv < s.grid.h && s.valid(nu, nv)) widest = std::max(widest, (s.unit_ray(nu, nv) - a).norm());
  }
  return widest;
}

ScanBounds scan_bounds(const TexelImage& s, const std::vector<Vec3f>& normals, int levels) {
  ScanBounds b;
  b.levels = levels;
  b.origin = s.sensor_origin();
  b.theta = s.theta;
  const Mat4d wfs = s.world_from_sensor();
  const Mat3d rot = wfs.block<3, 3>(0, 0);
  Vec3d lo = Vec3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  Vec3d normal_sum = Vec3d::Zero();
  const int w = s.grid.w, h = s.grid.h;
  const int su = std::max(1, w / 32), sv = std::max(1, h / 24);
  b.tiles_x = std::max(1, (w - 1 + kTileCells - 1) / kTileCells);
  b.tiles_y = std::max(1, (h - 1 + kTileCells - 1) / kTileCells);
  static_assert(kTileCells % (1 << (kMaxLodLevels - 1)) == 0, "a level's cell must not straddle tiles");
  b.tile_lo.assign(static_cast<size_t>(b.tiles_x) * b.tiles_y, Vec3d::Constant(std::numeric_limits<double>::infinity()));
  b.tile_hi.assign(b.tile_lo.size(), Vec3d::Constant(-std::numeric_limits<double>::infinity()));
  // A sample on a tile border is a corner of cells on both sides.
  auto add_to_tiles = [&](int u, int v, const Vec3d& p_lo, const Vec3d& p_hi) {
    const int tx = std::min(u / kTileCells, b.tiles_x - 1), ty = std::min(v / kTileCells, b.tiles_y - 1);
    const bool left = u % kTileCells == 0 && tx > 0 && u / kTileCells == tx;
    const bool up = v % kTileCells == 0 && ty > 0 && v / kTileCells == ty;
    for (int dy = up ? -1 : 0; dy <= 0; ++dy)
      for (int dx = left ? -1 : 0; dx <= 0; ++dx) {
        const size_t t = static_cast<size_t>(ty + dy) * b.tiles_x + (tx + dx);
        b.tile_lo[t] = b.tile_lo[t].cwiseMin(p_lo);
        b.tile_hi[t] = b.tile_hi[t].cwiseMax(p_hi);
      }
  };
  b.cells_per_sample = double(su) * sv;
  b.noise = s.noise;
  b.model = s.grid.model;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      if (!s.valid(u, v)) continue;
      if (u + 1 < w && v + 1 < h && s.valid(u + 1, v) && s.valid(u, v + 1) && s.valid(u + 1, v + 1)) b.full_triangles += 2;
      const Vec3d p = (wfs * s.point_sensor(u, v).homogeneous()).head<3>();
      const size_t i = s.index(u, v);
      // A boundary vertex is drawn up to half a cell (diagonally) from its sample (model/boundary.h);
      // theta is one axis's pitch, and the other's may be wider (a spherical grid's azimuth).
      const Vec3d reach = Vec3d::Constant(1.5 * s.range[i] * move_angle(s, u, v));
      lo = lo.cwiseMin(p - reach);
      hi = hi.cwiseMax(p + reach);
      add_to_tiles(u, v, p - reach, p + reach);
      if (i < normals.size()) normal_sum += rot * normals[i].cast<double>();
      if (u % su == 0 && v % sv == 0) {
        b.samples.push_back(p.cast<float>());
        b.cell.push_back(static_cast<float>(s.range[i] * cell_angle(s, u, v)));
      }
    }
  if (!std::isfinite(lo.x())) return b;
  b.empty = false;
  b.box_min = lo;
  b.box_max = hi;
  b.centre = (lo + hi) / 2;
  b.radius = (hi - lo).norm() / 2;
  // The normal cone: the mean direction and the widest angle from it.
  if (normal_sum.norm() > 1e-9) {
    b.cone_axis = normal_sum.normalized();
    double min_cos = 1;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const size_t i = s.index(u, v);
        if (!s.valid(u, v) || i >= normals.size() || normals[i].isZero()) continue;
        min_cos = std::min(min_cos, b.cone_axis.dot((rot * normals[i].cast<double>()).normalized()));
      }
    b.cone_angle = std::acos(std::clamp(min_cos, -1.0, 1.0));
  }
  return b;
}

double near_plane(const std::vector<ScanBounds>& bounds) {
  Vec3d lo = Vec3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const ScanBounds& b : bounds)
    if (!b.empty) lo = lo.cwiseMin(b.box_min), hi = hi.cwiseMax(b.box_max);
  const double extent = (hi - lo).norm();
  return std::isfinite(extent) && extent > 0 ? std::min(kNearPlane, 1e-3 * extent) : kNearPlane;
}

DepthRange depth_range(const std::vector<ScanBounds>& bounds, const Mat4d& world_from_camera,
                       const std::vector<int>& excluded) {
  const double model_near = near_plane(bounds);
  const Mat4d camera_from_world = world_from_camera.inverse();
  double t_lo = std::numeric_limits<double>::infinity(), t_hi = -t_lo;
  Vec3d lo = Vec3d::Constant(t_lo), hi = -lo;
  for (size_t i = 0; i < bounds.size(); ++i) {
    const ScanBounds& b = bounds[i];
    if (b.empty || std::find(excluded.begin(), excluded.end(), static_cast<int>(i)) != excluded.end()) continue;
    lo = lo.cwiseMin(b.box_min), hi = hi.cwiseMax(b.box_max);
    for (const Vec3d& c : box_corners(b.box_min, b.box_max, camera_from_world))
      t_lo = std::min(t_lo, -c.z()), t_hi = std::max(t_hi, -c.z());
  }
  const double extent = (hi - lo).norm();
  if (!std::isfinite(extent) || !std::isfinite(t_hi)) return {model_near, model_near * 1e9, model_near};
  // A margin of a tenth of the model's size: rounding in the boxes and in the vertex shader
  // is far smaller, and depth's precision scales with far - near, so it costs nothing.
  const double margin = 0.1 * extent + model_near;
  DepthRange r;
  r.model_near = model_near;
  r.near = std::max(model_near, t_lo - margin);
  r.far = std::max(t_hi + margin, r.near + margin);
  return r;
}

double expected_reliability(const ScanBounds& b, const Vec3d& eye, const Vec3d& target, double eye_cell) {
  const Vec3d to_sensor = b.origin - target, to_eye = eye - target;
  if (to_sensor.norm() < 1e-12 || to_eye.norm() < 1e-12) return 1.0;
  const double a_p = pov_confidence(to_sensor.normalized().dot(to_eye.normalized()));
  // The scan's cell at the target against the eye's pixel footprint there: sampling finer than
  // the eye's pixels is all the viewer can use.
  const double scan_cell = b.theta * to_sensor.norm();
  const double a_res = scan_cell > 0 ? std::min(1.0, eye_cell / scan_cell) : 1.0;
  return a_p * a_res;
}

std::vector<ScanChoice> select_scans(const std::vector<ScanBounds>& bounds, const CameraView& view,
                                     const RenderOptions& opts, bool composite) {
  std::vector<ScanChoice> out(bounds.size());
  const std::set<int> excluded(opts.exclude_scans.begin(), opts.exclude_scans.end());
  const Mat4d cam_from_world = view.world_from_camera.inverse();
  const Vec3d eye = view.world_from_camera.block<3, 1>(0, 3);
  const Intrinsics& k = view.intrinsics;
  const double near = near_plane(bounds);
  const Frustum frustum(k, 0.02 * std::max(k.w, k.h), near);
  const double f_eye = k.fy > 0 ? k.fy : 1.0;
  // A cell's size in output pixels along the axis with more pixels per radian: with fl_x > fl_y
  // a cell spans more pixels across than down, and fl_y alone let LOD coarsen past its limit.
  const double f_cell = std::max(f_eye, k.fx > 0 ? k.fx : 0.0);
  for (size_t i = 0; i < bounds.size(); ++i) {
    const ScanBounds& b = bounds[i];
    ScanChoice& c = out[i];
    if (excluded.count(static_cast<int>(i))) {
      c.why = ScanChoice::Why::Excluded;
      continue;
    }
    if (b.empty) {
      c.why = ScanChoice::Why::OutsideFrustum;
      continue;
    }
    if (!frustum.may_intersect(box_corners(b.box_min, b.box_max, cam_from_world))) {
      c.why = ScanChoice::Why::OutsideFrustum;
      continue;
    }
    if (composite) {
      // Every normal n within cone_angle of the axis and every point p in the sphere face away
      // (n . (eye - p) <= 0) when the axis, seen from the eye, is within 90 degrees minus the
      // cone and the sphere's angular radius of the direction to the centre.
      const Vec3d to_centre = b.centre - eye;
      const double d = to_centre.norm();
      if (d > b.radius * 1.001 && b.cone_angle < kPi / 2) {
        const double beta = std::acos(std::clamp(b.cone_axis.dot(to_centre / d), -1.0, 1.0));
        if (beta + b.cone_angle + std::asin(std::min(1.0, b.radius / d)) < kPi / 2 - 1e-3) {
          c.why = ScanChoice::Why::BackFacing;
          continue;
        }
      }
    }
    // Cell sizes on screen (output pixels) over the samples in view (all samples in front of the
    // eye when none is in view). The level keeps the 90th percentile under lod_pixels and the
    // largest under twice that: a scan's nearest few samples should not hold all of it fine.
    // The --max-scans score: the output pixels the scan's visible samples cover, each weighted by
    // its expected reliability there (a_p to the power beta, as in w, times expected_reliability's
    // resolution term). A scan that fills the view from beside the viewer outranks one that sees a
    // corner of it well.
    std::vector<double> px_in_view, px_front;
    double window_cells = 0;  // summed over the samples in view: the window's length in level-0 cells
    double served = 0;
    const double beta = opts.reliability.beta > 0 ? opts.reliability.beta : 1.0;
    for (size_t j = 0; j < b.samples.size(); ++j) {
      const Vec3d pw = b.samples[j].cast<double>();
      const Vec3d pc = (cam_from_world * pw.homogeneous()).head<3>();
      if (!(-pc.z() > near)) continue;
      const double px_level = b.cell[j] * f_cell / -pc.z();
      const double px = b.cell[j] * f_eye / -pc.z();  // the ranking's resolution term, as before
      px_front.push_back(px_level);
      if (frustum.contains(pc)) {
        px_in_view.push_back(px_level);
        const Vec3d to_sensor = (b.origin - pw).normalized(), to_eye = (eye - pw).normalized();
        const double a_p = std::pow(pov_confidence(to_sensor.dot(to_eye)), beta);
        const double a_res = px > 1 ? 1 / px : 1.0;  // the scan samples finer than the eye's pixels: no gain
        served += a_p * a_res * std::min(px * px, 1e6) * b.cells_per_sample;
        // tau (DESIGN §4, the front's noise taken as this scan's, facing the eye) along the eye
        // ray, seen from the sensor: its length across the sensor's rays, in cells.
        const double r = (pw - b.origin).norm(), sigma = b.noise.total(r, b.theta);
        const double tau = range_tolerance(sigma, sigma, -pc.z(), f_eye, 1.0, opts.reliability);
        const double across = std::sqrt(std::max(0.0, 1 - std::pow(to_sensor.dot(to_eye), 2)));
        window_cells += tau * across / std::max(1e-9, double(b.cell[j]));
      }
    }
    const size_t visible = px_in_view.size();
    std::vector<double>& px = visible ? px_in_view : px_front;
    c.drawn = true;
    c.tiles.assign(b.tile_lo.size(), 0);
    for (size_t t = 0; t < c.tiles.size(); ++t)
      if (b.tile_lo[t].x() <= b.tile_hi[t].x())
        c.tiles[t] = frustum.may_intersect(box_corners(b.tile_lo[t], b.tile_hi[t], cam_from_world));
    c.level = 0;
    if (opts.lod && !px.empty()) {
      std::sort(px.begin(), px.end());
      const double p90 = px[std::min(px.size() - 1, static_cast<size_t>(0.9 * static_cast<double>(px.size())))];
      const double largest = px.back();
      while (c.level + 1 < b.levels && p90 * double(1 << (c.level + 1)) <= opts.lod_pixels &&
             largest * double(1 << (c.level + 1)) <= 2 * opts.lod_pixels)
        ++c.level;
    }
    if (visible) c.walk_cells = 1 + window_cells / double(visible);
    // A spherical grid's walk goes in four straight pieces, each cell through its trigonometry
    // (fitted: about four times a pinhole grid's); xyz grids are not searched (passes draws them).
    if (b.model == DepthModel::Spherical) c.walk_cells *= 4;
    if (b.model == DepthModel::Xyz) c.walk_cells = 1;
    // As a fraction of the view (occlusion between scans not counted); a scan with no sample in
    // view keeps a small score by its centre, so the ranking stays total.
    const double view_px = double(std::max(1, k.w)) * std::max(1, k.h);
    c.score = visible ? served / view_px
                      : 1e-6 * expected_reliability(b, eye, b.centre, (b.centre - eye).norm() / f_eye);
  }
  if (opts.max_scans > 0) {
    std::vector<size_t> order;
    for (size_t i = 0; i < out.size(); ++i)
      if (out[i].drawn) order.push_back(i);
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return out[a].score > out[b].score; });
    for (size_t r = static_cast<size_t>(opts.max_scans); r < order.size(); ++r) {
      out[order[r]].drawn = false;
      out[order[r]].why = ScanChoice::Why::NotTopK;
    }
  }
  // Level of detail saves vertex work; a frame whose drawn scans hold few triangles at full
  // resolution has little to save (131072 triangles are about 12 ms on llvmpipe, 88 ns each) and
  // would only lose detail: it draws every scan at level 0. Small objects at small sizes were
  // 32 dB from their full-resolution renders (the Avocado's 26 k triangles at 80x60, DESIGN.md §6).
  if (opts.lod) {
    size_t total = 0;
    for (size_t i = 0; i < out.size(); ++i)
      if (out[i].drawn) total += bounds[i].full_triangles;
    if (total <= opts.lod_min_triangles)
      for (ScanChoice& c : out) c.level = 0;
  }
  return out;
}

}  // namespace texel::render
