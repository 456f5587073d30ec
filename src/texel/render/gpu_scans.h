#pragma once
// The scans of a model on the GPU (DESIGN.md §6): scans of equal depth model, grid size and
// colour size share texture arrays (one layer each) so one draw or one full-screen pass handles
// a whole group; a parameter block per scan in an SSBO. The discontinuity test (DESIGN.md §4)
// does not depend on the view, so it runs once at upload on the CPU (tessellate.cpp's
// triangle_rho_of): each group holds one element buffer with the surviving triangles of all its
// scans at every level of detail (model/lod.h; level-grid sample indices, scan after scan), and
// one SSBO holds every surviving triangle's a_t. Range, normal, ray and cell textures carry the
// levels as mip levels; the colour texture is the full-resolution image at every level.
#include <cstdint>
#include <vector>

#include "texel/gpu/gl_objects.h"
#include "texel/model/lod.h"
#include "texel/model/texel_image.h"
#include "texel/render/scan_select.h"

namespace texel::render {

// std430 mirror of ScanGpu in src/shaders/scan_common.glsl.
struct ScanGpu {
  float world_from_sensor[16], sensor_from_world[16], color_from_world[16];
  float grid[4], color_k[4], dist_k[4], dist_p[4], origin[4], noise[4], id_color[4];  // noise: sigma0, sigma1, group, fold
  int32_t info[4];  // depth model, layer, grid w, grid h
};
static_assert(sizeof(ScanGpu) == 3 * 64 + 8 * 16, "ScanGpu must match the std430 layout");

// One tile's slices (ScanBounds::tile_*) of a scan level's triangles. A level stores its
// triangles in two parts, each tile after tile: first those with a_t = 1 (nearly all of them),
// then the rest, so a run of neighbouring tiles is one contiguous slice of each part. Only the
// rest have an entry in the a_t buffer: passes that need a_t draw the first part with a_t = 1
// fixed and the rest with gl_PrimitiveID, which llvmpipe makes expensive (frame.h draw_group_a_t).
struct TileSlice {
  GLuint first_index[2] = {0, 0};  // into the group's element buffer, per part (a_t = 1, the rest)
  GLuint index_count[2] = {0, 0};  // per part; 0: none of this level's triangles in the tile
  GLuint instance = 0;  // its row of the vertex attributes (the a_t base of the tile's rest)
  GLuint indices() const { return index_count[0] + index_count[1]; }
};

// One scan's slice, at one level, of its group's element buffer and of the a_t buffer.
struct ScanTriangles {
  GLuint first_index = 0;    // into the group's element buffer (indices, not bytes)
  GLuint index_count = 0;    // 3 per surviving triangle
  GLuint a_t_count = 0;      // its triangles with a_t < 1 or a moved corner (the second part; TileSlice)
  std::vector<TileSlice> tiles;  // the same triangles by tile (frustum culling per tile)
};

struct ScanGroup {
  DepthModel model = DepthModel::Pinhole;
  int grid_w = 0, grid_h = 0, color_w = 0, color_h = 0;
  std::vector<int> scans;  // model indices in ascending order; a scan's layer is its position here
  int levels = 1;          // LOD levels (mip levels of range, normals, rays, cells)
  gpu::Texture range, normals, rays, cells, color;
  gpu::Buffer elements;    // surviving triangles of every scan of the group, every level
  std::vector<std::vector<ScanTriangles>> triangles;  // per layer, per level
};

// GPU memory of one scan, bytes.
struct ScanMemory {
  size_t textures = 0;   // range, normals, rays, cells (all levels) and colour (mipmapped)
  size_t triangles = 0;  // indices and a_t, all levels
  size_t params = 0;
  size_t triangle_count = 0;  // at full resolution
  size_t total() const { return textures + triangles + params; }
};

class GpuScans {
 public:
  // Uploads every scan (the context must be current). Triangles another scan sees through are
  // not drawn (model/free_space.h); the scans in `no_evidence` (those a frame excludes) give no
  // such evidence, so an excluded scan does not shape what is drawn.
  explicit GpuScans(const TexelModel& model, const std::vector<int>& no_evidence = {});
  const std::vector<ScanGroup>& groups() const { return groups_; }
  GLuint params() const { return params_.id(); }
  // Buffer texture (R32F) of a_t per surviving triangle with a_t < 1 or a moved corner (negated:
  // gpu_scans.cpp prepare_scan), all scans and levels (TileSlice::instance).
  GLuint triangle_reliability() const { return triangle_a_t_texture_.id(); }
  // The buffers behind it and behind the tiles' attribute rows (4 ints per TileSlice::instance:
  // scan, a_t base, level, 0), for tests that check the upload.
  GLuint triangle_a_t_buffer() const { return triangle_a_t_.id(); }
  GLuint tile_attribs() const { return scan_attribs_.id(); }
  // Vertex array of the scan draws: attribute 0 (ivec4 scan index, a_t base of the rest, level) per
  // instance, indexed by baseInstance = a TileSlice's instance; draw_group sets the elements.
  GLuint vao() const { return vao_.id(); }
  // sigma_ref of the range confidence: min over scans of sigma_i(r_1) (DESIGN.md §4).
  double sigma_ref() const { return sigma_ref_; }
  // Whether some sample with a return has no colour (outside its image: scan_has_color).
  bool has_uncoloured() const { return uncoloured_; }
  // Whether, with such samples, some scan's colour camera has a lens: its image's border is curved
  // in the camera's axes (and not convex near the corners under a barrel lens, so even a triangle
  // between coloured samples may leave it), so it needs the per-fragment test; undistorted scans
  // are clipped to their colour frustum's four planes instead (scan.vert.glsl).
  bool needs_color_test() const { return uncoloured_ && distorted_; }
  // The world point the GPU's coordinates are relative to: the model's centre (the origin for a
  // model without a point). Scans and frames are uploaded as offsets from it, computed in double,
  // so that a model anywhere (UTM, ECEF, a few km out) renders as sharply as one at the origin.
  const Vec3d& render_origin() const { return origin_; }
  // Maps world coordinates to the GPU's (a translation by -render_origin()).
  Mat4d gpu_from_world() const;
  size_t bytes(size_t scan) const { return memory_.at(scan).total(); }
  const ScanMemory& memory(size_t scan) const { return memory_.at(scan); }
  size_t scan_count() const { return memory_.size(); }
  const std::vector<ScanBounds>& bounds() const { return bounds_; }
  // Binds a group's textures to units 0..3 and 8 (scan_textures.glsl).
  void bind(const ScanGroup& g) const;

 private:
  std::vector<ScanGroup> groups_;
  gpu::Buffer params_, triangle_a_t_, scan_attribs_;
  gpu::Texture triangle_a_t_texture_;
  gpu::VertexArray vao_;
  std::vector<ScanMemory> memory_;
  std::vector<ScanBounds> bounds_;
  double sigma_ref_ = 1;
  bool uncoloured_ = false;
  bool distorted_ = false;
  Vec3d origin_ = Vec3d::Zero();
};

// The parameter block of one scan (layer: its place in group number `group`).
ScanGpu scan_params(const TexelImage& s, int layer, int index, int group, const Mat4d& gpu_from_world);

}  // namespace texel::render
