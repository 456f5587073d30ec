#pragma once
// Where a scan's drawn mesh ends (DESIGN.md §3 "Silhouettes"). A sample stands for the surface over
// its whole cell of the grid, half a sample each way, but the triangles between samples end at the
// outermost samples' centres: half a sample short at the grid's border and along every depth edge
// and hole. The renderer moves each boundary vertex half a cell outward along the grid's axes
// (keeping its range), so that the drawn surface reaches as far as its samples do.
#include <cstdint>
#include <vector>

#include "texel/model/lod.h"

namespace texel {

// A sample's outward move in half cells, dx, dy in {-1, 0, 1} (v grows down the grid), packed as
// (dx + 1) + 3 (dy + 1); kNotMoved for an interior sample, one without a drawn triangle, or an xyz
// grid's (whose rays are not a function of the grid position).
constexpr uint8_t kNotMoved = 4;
inline int moved_dx(uint8_t code) { return code % 3 - 1; }
inline int moved_dy(uint8_t code) { return code / 3 - 1; }

// Per sample of a w x h grid (v w + u), from level 0's drawn triangles (LodLevel::cells): a sample
// moves left when its grid edge to the left neighbour is in no drawn triangle and its edge to the
// right one is (likewise right, up and down). A border or a depth edge moves outward, a corner
// diagonally, a vertex inside the surface or at a concave corner stays; where the cells' diagonal
// split leaves a notch at a corner of a hole, the vertices beside it move into it, and a vertex
// with all four edges moves diagonally into an empty cell it is a corner of both triangles of.
std::vector<uint8_t> boundary_moves(const LodLevel& level0, int w, int h);

}  // namespace texel
