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
// (dx + 1) + 3 (dy + 1); kNotMoved for an interior sample or one without a drawn triangle (an xyz
// grid's moved ray is extrapolated from its neighbours': render/gpu_scans.cpp). A diagonal move into one empty cell
// (a vertex whose four edges are all drawn) adds kIntoCell: its reach is that cell's quadrant only,
// where a border's corner reaches along both of its sides too.
constexpr uint8_t kNotMoved = 4;
constexpr uint8_t kIntoCell = 9;
inline int moved_dx(uint8_t code) { return code % kIntoCell % 3 - 1; }
inline int moved_dy(uint8_t code) { return code % kIntoCell / 3 - 1; }
inline bool moves_into_cell(uint8_t code) { return code >= kIntoCell; }

// Per sample of a w x h grid (v w + u), from level 0's drawn triangles (LodLevel::cells): a sample
// moves left when its grid edge to the left neighbour is in no drawn triangle and its edge to the
// right one is (likewise right, up and down). A border or a depth edge moves outward, a corner
// diagonally, a vertex inside the surface or at a concave corner stays; where the cells' diagonal
// split leaves a notch at a corner of a hole, the vertices beside it move into it, and a vertex
// with all four edges moves diagonally into an empty cell it is a corner of both triangles of.
std::vector<uint8_t> boundary_moves(const LodLevel& level0, int w, int h);

// The unit ray (sensor axes) that sample (u, v) with move `code` is drawn along: the grid's ray half
// a cell along the move (pinhole, spherical: scan_textures.glsl drawn_point), or for an xyz grid its
// own ray extrapolated half a cell away from the neighbour opposite the move (that neighbour's edge
// is drawn, so it has a return). Its own ray when it does not move.
Vec3d moved_ray(const TexelImage& s, int u, int v, uint8_t code);

// Whether any corner of a triangle (three grid sample indices) moves.
inline bool triangle_moves(const std::vector<uint8_t>& moves, const uint32_t* corners) {
  return moves[corners[0]] != kNotMoved || moves[corners[1]] != kNotMoved || moves[corners[2]] != kNotMoved;
}

// Per level-0 cell (v w + u, as LodLevel::cells): bit n (n = (dx + 1) + 3 (dy + 1), n != 4) when
// a triangle drawn at any level from the neighbour cell (u + dx, v + dy), or from the coarse cell
// holding it, reaches over this cell through a moved corner (its corners' moved positions' box
// overlaps the cell), and bit 4 when a corner of the cell itself moves. What the projective walk
// searches where moved vertices reach (projective.frag.glsl nearest_reached).
std::vector<uint16_t> reached_cells(const std::vector<LodLevel>& lod, const std::vector<uint8_t>& moves, int w, int h);

}  // namespace texel
