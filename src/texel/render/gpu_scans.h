#pragma once
// The scans of a model on the GPU (DESIGN.md §6): scans of equal depth model, grid size and
// colour size share texture arrays (one layer each) so one draw or one full-screen pass handles
// a whole group; one index buffer per grid size; a parameter block per scan in an SSBO.
#include <cstdint>
#include <map>
#include <vector>

#include "texel/gpu/gl_objects.h"
#include "texel/model/texel_image.h"

namespace texel::render {

// std430 mirror of ScanGpu in src/shaders/scan_common.glsl.
struct ScanGpu {
  float world_from_sensor[16], sensor_from_world[16], color_from_sensor[16], color_from_world[16];
  float grid[4], color_k[4], dist_k[4], dist_p[4], origin[4], noise[4], id_color[4];
  int32_t info[4];  // depth model, layer, grid w, grid h
};
static_assert(sizeof(ScanGpu) == 4 * 64 + 8 * 16, "ScanGpu must match the std430 layout");

struct ScanGroup {
  DepthModel model = DepthModel::Pinhole;
  int grid_w = 0, grid_h = 0, color_w = 0, color_h = 0;
  std::vector<int> scans;  // model indices in ascending order; a scan's layer is its position here
  gpu::Texture range, normals, rays, color;
  GLuint index_buffer = 0;  // shared by every group of this grid size
  GLsizei index_count = 0;
};

class GpuScans {
 public:
  // Uploads every scan (the context must be current).
  explicit GpuScans(const TexelModel& model);
  const std::vector<ScanGroup>& groups() const { return groups_; }
  GLuint params() const { return params_.id(); }
  // sigma_ref of the range confidence: min over scans of sigma_i(r_1) (DESIGN.md §4).
  double sigma_ref() const { return sigma_ref_; }
  size_t bytes(size_t scan) const { return bytes_.at(scan); }
  size_t scan_count() const { return bytes_.size(); }
  // Binds a group's textures to units 0..3 (scan_textures.glsl).
  void bind(const ScanGroup& g) const;

 private:
  std::vector<ScanGroup> groups_;
  std::map<std::pair<int, int>, gpu::Buffer> index_buffers_;
  gpu::Buffer params_;
  std::vector<size_t> bytes_;
  double sigma_ref_ = 1;
};

// The parameter block of one scan (layer: its place in its group).
ScanGpu scan_params(const TexelImage& s, int layer, int index);

}  // namespace texel::render
