#include "texel/model/boundary.h"

#include <algorithm>
#include <cmath>

#include "texel/core/error.h"

namespace texel {

Vec3d moved_ray(const TexelImage& s, int u, int v, uint8_t code) {
  if (code == kNotMoved) return s.unit_ray(u, v);
  const int du = moved_dx(code), dv = moved_dy(code);
  if (s.grid.model != DepthModel::Xyz) return s.grid.unit_ray_at(u + 0.5 + 0.5 * du, v + 0.5 + 0.5 * dv);
  const Vec3d r = s.unit_ray(u, v);
  Vec3d moved = r;
  const int w = s.grid.w, h = s.grid.h;
  if (du != 0 && u - du >= 0 && u - du < w && s.valid(u - du, v)) moved += 0.5 * (r - s.unit_ray(u - du, v));
  if (dv != 0 && v - dv >= 0 && v - dv < h && s.valid(u, v - dv)) moved += 0.5 * (r - s.unit_ray(u, v - dv));
  return moved.norm() > 0 ? Vec3d(moved.normalized()) : r;
}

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
      int into_cell = 0;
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
          into_cell = kIntoCell;
        }
      }
      moves[size_t(v) * size_t(w) + size_t(u)] = static_cast<uint8_t>((dx + 1) + 3 * (dy + 1) + into_cell);
    }
  return moves;
}

std::vector<uint16_t> reached_cells(const std::vector<LodLevel>& lod, const std::vector<uint8_t>& moves, int w, int h) {
  TEXEL_CHECK(moves.size() == size_t(w) * size_t(h), "reached_cells: one move per sample");
  std::vector<uint16_t> reached(size_t(w) * size_t(h), 0);
  for (int v = 0; v + 1 < h; ++v)
    for (int u = 0; u + 1 < w; ++u) {
      bool moved = false;
      for (int k = 0; k < 4; ++k) moved = moved || moves[size_t(v + k / 2) * size_t(w) + size_t(u + k % 2)] != kNotMoved;
      if (moved) reached[size_t(v) * size_t(w) + size_t(u)] |= 1u << 4;
    }
  for (const LodLevel& lv : lod)
    for (size_t t = 0; 3 * t < lv.indices.size(); ++t) {
      const uint32_t* c = &lv.indices[3 * t];
      if (!triangle_moves(moves, c)) continue;
      // The triangle's own extent (its corners unmoved: a cell of its level) and its moved box, in
      // cell coordinates (sample (u, v) at (u, v)).
      int hu0 = w, hv0 = h, hu1 = 0, hv1 = 0;
      double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
      for (int k = 0; k < 3; ++k) {
        const int u = static_cast<int>(c[k] % uint32_t(w)), v = static_cast<int>(c[k] / uint32_t(w));
        hu0 = std::min(hu0, u), hv0 = std::min(hv0, v), hu1 = std::max(hu1, u), hv1 = std::max(hv1, v);
        const double x = u + 0.5 * moved_dx(moves[c[k]]), y = v + 0.5 * moved_dy(moves[c[k]]);
        x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
      }
      for (int cv = std::max(0, int(std::floor(y0))); cv <= std::min(h - 2, int(std::ceil(y1)) - 1); ++cv)
        for (int cu = std::max(0, int(std::floor(x0))); cu <= std::min(w - 2, int(std::ceil(x1)) - 1); ++cu) {
          // The nearest cell of the triangle's own extent: a neighbour (a reach is half a cell).
          const int du = std::clamp(cu, hu0, std::max(hu0, hu1 - 1)) - cu, dv = std::clamp(cv, hv0, std::max(hv0, hv1 - 1)) - cv;
          if (du == 0 && dv == 0) continue;
          TEXEL_CHECK(std::abs(du) <= 1 && std::abs(dv) <= 1, "reached_cells: a reach of more than one cell");
          reached[size_t(cv) * size_t(w) + size_t(cu)] |= uint16_t(1u << ((du + 1) + 3 * (dv + 1)));
        }
    }
  return reached;
}

}  // namespace texel
