#pragma once
// Which scans a view draws, and at which level of detail (issue 7): frustum culling on each
// scan's bounding box, back-facing scan culling on its normal cone, the screen-adaptive level
// (the coarsest whose cells stay under opts.lod_pixels output pixels at the scan's nearest
// visible sample), and --max-scans K: the K scans of highest expected reliability for the view,
// like the k nearest cameras of unstructured lumigraph rendering.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "texel/model/texel_image.h"

namespace texel::render {

struct RenderOptions;

// What selection needs of a scan, computed once at upload.
struct ScanBounds {
  Vec3d box_min = Vec3d::Zero(), box_max = Vec3d::Zero();  // world AABB of its samples
  Vec3d centre = Vec3d::Zero();                           // bounding sphere
  double radius = 0;
  Vec3d cone_axis = Vec3d::UnitZ();  // world normals lie within cone_angle of it
  double cone_angle = 3.2;           // > pi/2: no culling possible
  Vec3d origin = Vec3d::Zero();      // sensor origin (world)
  double theta = 0;                  // angular pitch of the grid
  std::vector<Vec3f> samples;        // up to ~32 x 24 world points spread over the grid
  std::vector<float> cell;           // world size of one full-resolution cell at each (r theta)
  double cells_per_sample = 1;      // grid cells each of `samples` stands for
  RangeNoise noise;                  // the scan's range noise (the compliance window's length)
  DepthModel model = DepthModel::Pinhole;
  int levels = 1;                    // LOD levels uploaded
  size_t full_triangles = 0;         // at level 0: two per grid cell whose four corners have returns (at most)
  bool empty = true;                 // no sample with a return
  // Tiles of kTileCells x kTileCells grid cells (the last row and column may be smaller): the
  // world AABB of the samples on each tile's cells, border samples included, so that it holds
  // every triangle whose cell starts in the tile at every level (a level's cells are at most
  // 2^(kMaxLodLevels-1) cells wide and aligned to that, which divides kTileCells). Empty tiles
  // have lo > hi.
  int tiles_x = 1, tiles_y = 1;
  std::vector<Vec3d> tile_lo, tile_hi;  // tiles_x * tiles_y, row-major (double: exact far from the origin)
};

constexpr int kTileCells = 64;

// The tile of a triangle whose least sample column and row are (u, v).
inline int tile_of(const ScanBounds& b, int u, int v) {
  return std::min(v / kTileCells, b.tiles_y - 1) * b.tiles_x + std::min(u / kTileCells, b.tiles_x - 1);
}

// normals: estimate_normals(scan) (sensor axes).
ScanBounds scan_bounds(const TexelImage& scan, const std::vector<Vec3f>& normals, int levels);

struct ScanChoice {
  bool drawn = false;
  int level = 0;
  double score = 0;  // expected reliability (--max-scans ranking); 0 when culled
  // The projective compositor's expected walk per search: full-resolution grid cells that the
  // range-compliance window spans, projected into the scan (mean over the samples in view), plus 1.
  double walk_cells = 1;
  // Drawn scans: per tile (ScanBounds::tile_*), whether its box may reach the view's frustum (the
  // same frustum and margin as the scan's own test); empty tiles are not visible.
  std::vector<uint8_t> tiles;
  enum class Why { Drawn, Excluded, OutsideFrustum, BackFacing, NotTopK } why = Why::Drawn;
};

// The near plane of a model's views: 1 mm (view_math.h kNearPlane), or 1e-3 of the extent of the
// scans' boxes where that is less (a model under a metre across), so that one a few millimetres
// across is not clipped away. depth_range's near plane is never closer.
double near_plane(const std::vector<ScanBounds>& bounds);

// The depth planes of a view (camera z-depths, near < far): they hug the boxes of the scans not
// excluded (which hold every drawn vertex, boundary moves included) with a margin, near no closer
// than near_plane; a model with scans left out renders as the model without them. A
// depth buffer spans only the model's depths then, so a point rebuilt from it is as precise from
// 100 km away as from 10 m (DESIGN.md "Units and scale").
struct DepthRange {
  double near = 0, far = 0;
  double model_near = 0;  // near_plane of all the scans (the scale of a sensor's own near cut)
};
DepthRange depth_range(const std::vector<ScanBounds>& bounds, const Mat4d& world_from_camera,
                       const std::vector<int>& excluded = {});

// Per scan. composite: best / blend / xray (only there are back-facing scans invisible; the
// default mode's plain z-buffer shows back faces).
std::vector<ScanChoice> select_scans(const std::vector<ScanBounds>& bounds, const CameraView& view,
                                     const RenderOptions& opts, bool composite);

// Expected reliability of a scan for a viewer at `eye` looking at `target` (both world): the
// agreement of the directions from the target to the scan's sensor and to the eye, times how
// much of the viewer's resolution the scan's sampling supports there.
double expected_reliability(const ScanBounds& b, const Vec3d& eye, const Vec3d& target, double eye_cell);

}  // namespace texel::render
