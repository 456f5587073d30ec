#pragma once
// CPU tessellation reference (DESIGN.md §4): row-by-column triangles per scan, samples
// without a return skipped, triangles across depth jumps (rho >= 6) rejected, normals from
// the range grid smoothed over a 3x3 window and oriented towards the sensor.
#include <cstdint>
#include <optional>
#include <vector>

#include "texel/model/texel_image.h"

namespace texel {
class FreeSpace;
}

namespace texel {

// Per-sample normals in sensor axes (zero where no return or no usable neighbours).
std::vector<Vec3f> estimate_normals(const TexelImage& scan);

struct ScanMesh {
  std::vector<Vec3f> positions;          // world frame, one per grid sample (grid order)
  std::vector<Vec3f> normals;            // world frame
  std::vector<Eigen::Vector2f> texcoords;  // colour image, normalised [0,1], v down
  std::vector<uint32_t> indices;         // kept triangles, 3 per triangle
  std::vector<float> triangle_reliability;  // a_t per kept triangle
  size_t rejected = 0;                   // triangles dropped by the discontinuity test
};

// Cell (u, v) is split into (u,v)-(u,v+1)-(u+1,v) and (u+1,v)-(u,v+1)-(u+1,v+1); the GPU draws
// the same triangles (render/gpu_scans.cpp builds them at upload and stores them by tile). With
// free-space evidence (free_space.h), triangles another scan sees through are dropped too.
ScanMesh tessellate(const TexelImage& scan, const FreeSpace* free_space = nullptr);

// The triangles the discontinuity test keeps (DESIGN.md §4), in that order and cell split: cells
// in row order; a triangle touching a sample without a return is not drawn, nor one with rho >= 6.
// Appends three grid indices and a_t per kept triangle; returns how many were rejected. The GPU
// draws exactly these (render/gpu_scans.cpp).
size_t surviving_triangles(const TexelImage& scan, std::vector<uint32_t>& indices, std::vector<float>& a_t,
                           const FreeSpace* free_space = nullptr);

// A texel is a range sample with a colour (DESIGN.md §3): a sample whose point projects outside
// its colour image ([0, w] x [0, h]), behind the colour camera or beyond the fold of its lens
// has none; drawn, it would take the image's border colour. The renderer discards such fragments
// (scan_has_color in scan_common.glsl); the PLY export, whose colours are per vertex, drops the
// triangles that touch such a sample. Per grid sample: 1 where it has a return and a colour.
std::vector<uint8_t> coloured_samples(const TexelImage& scan);

// rho of the triangle with grid samples a, b, c (all valid), DESIGN.md §4; kRhoDrop (not drawn)
// when rho > kFreeSpaceRho and free_space says another scan sees through its centre.
double triangle_rho_of(const TexelImage& scan, uint32_t a, uint32_t b, uint32_t c,
                       const FreeSpace* free_space = nullptr);

}  // namespace texel
