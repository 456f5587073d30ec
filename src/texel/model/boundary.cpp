#include "texel/model/boundary.h"

#include "texel/core/error.h"

namespace texel {

std::vector<uint8_t> boundary_moves(const LodLevel& level0, int w, int h) {
  TEXEL_CHECK(w >= 2 && h >= 2 && level0.w == w && level0.h == h && level0.cells.size() == size_t(w) * size_t(h),
              "boundary_moves: level 0 of the grid");
  // Triangle `tri` (0 lower: corners (u, v), (u, v + 1), (u + 1, v); 1 upper: (u + 1, v), (u, v + 1),
  // (u + 1, v + 1)) of cell (u, v) is drawn.
  auto drawn = [&](int u, int v, int tri) {
    if (u < 0 || v < 0 || u > w - 2 || v > h - 2) return false;
    return ((level0.cells[size_t(v) * size_t(w) + size_t(u)] >> tri) & 1u) != 0;
  };
  std::vector<uint8_t> moves(size_t(w) * size_t(h), kNotMoved);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      // The grid edges from sample (u, v) to its four neighbours, each in the mesh when a drawn
      // triangle has it: to the left (u - 1, v) and up (u, v - 1), right (u + 1, v) and down
      // (u, v + 1).
      const bool left = drawn(u - 1, v, 0) || drawn(u - 1, v - 1, 1);
      const bool up = drawn(u, v - 1, 0) || drawn(u - 1, v - 1, 1);
      const bool right = drawn(u, v, 0) || drawn(u, v - 1, 1);
      const bool down = drawn(u, v, 0) || drawn(u - 1, v, 1);
      int dx = left == right ? 0 : left ? 1 : -1;
      int dy = up == down ? 0 : up ? 1 : -1;
      // With all four edges in the mesh, a vertex beside a cell whose two triangles both are missing
      // (it is a corner of both: the cell left-below or right-above it) moves into it diagonally:
      // the corner of a hole whose far corner is an object's corner, or a missing sample.
      if (left && right && up && down) {
        auto empty = [&](int cu, int cv) {
          return cu >= 0 && cv >= 0 && cu <= w - 2 && cv <= h - 2 && !drawn(cu, cv, 0) && !drawn(cu, cv, 1);
        };
        const bool below_left = empty(u - 1, v), above_right = empty(u, v - 1);
        if (below_left != above_right) {
          dx = below_left ? -1 : 1;
          dy = below_left ? 1 : -1;
        }
      }
      moves[size_t(v) * size_t(w) + size_t(u)] = static_cast<uint8_t>((dx + 1) + 3 * (dy + 1));
    }
  return moves;
}

}  // namespace texel
