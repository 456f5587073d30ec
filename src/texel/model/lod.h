#pragma once
// The discontinuity-aware level-of-detail pyramid of a range grid (issue 7, DESIGN.md §6).
// A cell of level L covers 2^L x 2^L cells of the grid; its corners are grid samples, so only
// geometry coarsens (colour still comes from the full-resolution image through each vertex's own
// projection). A coarse cell is *whole* when its four children are whole and both its triangles
// pass the discontinuity test at its own pitch (theta 2^L); a cell over a depth jump or a hole is
// never whole. Drawing at level L draws each region at the coarsest level <= L at which it is
// whole, down to the full-resolution triangles along jumps and holes, so coarse levels neither
// bridge nor widen what the full grid leaves open. Where a coarse cell meets finer ones, fan
// triangles from its edge to the finer vertices on it close the T-junctions: no cracks. A
// coarse triangle's a_t is the smaller of its own and the least a_t beneath it.
#include <cstdint>
#include <vector>

#include "texel/model/texel_image.h"

namespace texel {
class FreeSpace;
}

namespace texel {

constexpr int kMaxLodLevels = 6;

struct LodLevel {
  int w = 0, h = 0, step = 1;  // cells' corner grid: (grid - 1) / 2^L + 1 samples, 2^L apart
  // Per cell (index v w + u of the corner grid): bits 0..1 which triangles are drawn at this
  // level (level 0: lower, upper; coarser: 3 when whole, else 0); bits 2..15 the least a_t of
  // the grid triangles beneath it (cell_child_a_t), 1 at level 0.
  std::vector<uint16_t> cells;
  std::vector<float> cell_min_a_t;  // least a_t of the drawn grid triangles in each whole cell
  std::vector<uint32_t> indices;    // what drawing at this level draws: grid sample indices, 3 per triangle
  std::vector<float> a_t;           // per triangle
  size_t seam_triangles = 0;        // of them, fans closing T-junctions
};

inline uint16_t pack_cell(unsigned bits, float child_a_t) {
  return static_cast<uint16_t>((bits & 3u) | (static_cast<unsigned>(child_a_t * 16383.0f + 0.5f) << 2));
}
inline float cell_child_a_t(uint16_t cell) { return static_cast<float>(cell >> 2) / 16383.0f; }

// Levels 0 .. n-1; level 0 draws exactly surviving_triangles().
std::vector<LodLevel> build_lod(const TexelImage& scan, int max_levels = kMaxLodLevels,
                                const FreeSpace* free_space = nullptr);

// How many levels a w x h grid has (at most max_levels; a level needs at least 2 x 2 corners).
int lod_level_count(int w, int h, int max_levels = kMaxLodLevels);

}  // namespace texel
