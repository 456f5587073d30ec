// A scan's surface reaches as far as its samples do (model/boundary.h, DESIGN.md §3
// "Silhouettes"): each sample stands for its whole cell of the grid, so the drawn surface ends half
// a sample beyond the outermost sample centres, at the grid's border and along a depth edge, and no
// further. Seen from the scan's own pose at 4x its resolution, rectangles whose edges lie on cell
// borders cover exactly their pixels; before the boundary vertices moved, a strip two pixels wide
// (half a scan cell) was missing along every edge: the backdrop's border showed the background,
// the square's edge the backdrop.
#include "render/render_support.h"
#include "texel/model/boundary.h"
#include "texel/model/lod.h"

using namespace texel;
using namespace texel::test;
using render::Compositor;
using render::Mode;

namespace {

// A white square 0.5 m wide at z = 0.5 in front of a blue backdrop 2 m wide at z = 0, scanned from
// (0, 0, 2) with f = 60 on a 64 x 48 grid: the square's edges project onto cell borders 10 cells
// from the centre (0.25 m at 1.5 m range), the backdrop's sides 30 cells out (1 m at 2 m); the
// backdrop fills the grid's height, so the grid's top and bottom rows are its border there.
const Eigen::Vector3i kWhite(240, 240, 240), kBlue(40, 60, 200);

TexelModel square_on_backdrop() {
  Scene s;
  s.rects.push_back(Rect{2, 0.5, {-0.25, -0.25}, {0.25, 0.25}, kWhite, kWhite});
  s.rects.push_back(Rect{2, 0.0, {-1.0, -1.0}, {1.0, 1.0}, kBlue, kBlue});
  std::vector<TexelImage> scans;
  scans.push_back(scan_scene(s, look_at({0, 0, 2}, {0, 0, 0}, Vec3d(0, 1, 0)), {64, 48, 60, 0, 1}));
  return make_model(std::move(scans));
}

// The same scan as an xyz grid (a structured scan: each sample's ray stored, zero where no return).
TexelModel as_xyz(const TexelModel& pinhole) {
  std::vector<TexelImage> scans;
  for (TexelImage s : pinhole.scans) {
    s.xyz_rays.assign(s.range.size(), Vec3f::Zero());
    for (int v = 0; v < s.grid.h; ++v)
      for (int u = 0; u < s.grid.w; ++u)
        if (s.valid(u, v)) s.xyz_rays[s.index(u, v)] = s.unit_ray(u, v).cast<float>();
    s.grid.model = DepthModel::Xyz;
    s.finalize();
    scans.push_back(std::move(s));
  }
  return make_model(std::move(scans));
}

// What a 256 x 192 view from the scan's pose (f = 240) must show at pixel (x, y): 0 uncovered, 1
// the square, 2 the backdrop. The edges lie on pixel borders, half a pixel from every centre.
int expected_class(int x, int y) {
  const bool in_sq = x >= 4 * (32 - 10) && x < 4 * (32 + 10) && y >= 4 * (24 - 10) && y < 4 * (24 + 10);
  if (in_sq) return 1;
  return x >= 4 * (32 - 30) && x < 4 * (32 + 30) ? 2 : 0;
}

// Whether (x, y) lies at least `d` pixels from every edge of expected_class.
bool away_from_edges(int x, int y, int d) {
  for (int dy = -d; dy <= d; ++dy)
    for (int dx = -d; dx <= d; ++dx)
      if (expected_class(x + dx, y + dy) != expected_class(x, y)) return false;
  return true;
}

}  // namespace

TEST(Silhouette, BoundarySamplesMoveHalfACellOutward) {
  // A 4 x 3 grid whose cells are all drawn: the border moves outward, corners diagonally, the
  // interior stays.
  LodLevel l0;
  l0.w = 4;
  l0.h = 3;
  l0.cells.assign(12, 0);
  for (int v = 0; v < 2; ++v)
    for (int u = 0; u < 3; ++u) l0.cells[size_t(v) * 4 + u] = 3;
  std::vector<uint8_t> m = boundary_moves(l0, 4, 3);
  auto move = [&](int u, int v) { return std::pair(moved_dx(m[size_t(v) * 4 + u]), moved_dy(m[size_t(v) * 4 + u])); };
  EXPECT_EQ(move(0, 0), std::pair(-1, -1));
  EXPECT_EQ(move(3, 0), std::pair(1, -1));
  EXPECT_EQ(move(3, 2), std::pair(1, 1));
  EXPECT_EQ(move(1, 0), std::pair(0, -1));
  EXPECT_EQ(move(0, 1), std::pair(-1, 0));
  EXPECT_EQ(move(1, 1), std::pair(0, 0));
  EXPECT_EQ(move(2, 1), std::pair(0, 0));
  // Only the lower triangle of cell (0, 0) (corners (0, 0), (0, 1), (1, 0)): the sample (1, 1)
  // beside the missing upper one keeps its edges to all four neighbours.
  l0.cells[0] = 1;
  m = boundary_moves(l0, 4, 3);
  EXPECT_EQ(move(1, 1), std::pair(0, 0));
  EXPECT_EQ(move(0, 0), std::pair(-1, -1));
  // The two triangles on the edge (1, 0)-(1, 1) missing: sample (1, 1) moves up into the gap, though
  // triangles above it on both sides are drawn.
  l0.cells[0] = 1;  // cell (0, 0): lower only
  l0.cells[1] = 2;  // cell (1, 0): upper only
  m = boundary_moves(l0, 4, 3);
  EXPECT_EQ(move(1, 1), std::pair(0, -1));
  EXPECT_EQ(move(2, 1), std::pair(0, 0));
  // Cell (1, 0) empty: sample (1, 1), a corner of both its triangles and with its four edges in
  // the mesh, moves diagonally into it; (2, 0), its other such corner, on the border, moves out
  // and left along its missing edge; (2, 1), a corner of one of them, stays.
  l0.cells.assign(12, 0);
  for (int v = 0; v < 2; ++v)
    for (int u = 0; u < 3; ++u) l0.cells[size_t(v) * 4 + u] = 3;
  l0.cells[1] = 0;
  m = boundary_moves(l0, 4, 3);
  EXPECT_EQ(move(1, 1), std::pair(1, -1));
  EXPECT_TRUE(moves_into_cell(m[1 * 4 + 1]));
  EXPECT_EQ(move(2, 0), std::pair(-1, -1));
  EXPECT_FALSE(moves_into_cell(m[0 * 4 + 2]));
  EXPECT_EQ(move(2, 1), std::pair(0, 0));
  // Nothing drawn: nothing moves.
  l0.cells.assign(12, 0);
  m = boundary_moves(l0, 4, 3);
  for (uint8_t c : m) EXPECT_EQ(c, kNotMoved);
}

TEST(Silhouette, AScanCoversItsSamplesCellsToTheEdge) {
  const TexelModel pinhole = square_on_backdrop();
  // An xyz grid's samples move too: its moved rays are extrapolated from the neighbours' (exact
  // for these rays, which are a pinhole's); projective draws xyz grids with passes.
  const TexelModel xyz = as_xyz(pinhole);
  const CameraView v = make_view(look_at({0, 0, 2}, {0, 0, 0}, Vec3d(0, 1, 0)), 256, 192, 240);
  struct Run {
    const TexelModel* m;
    Mode mode;
    Compositor comp;
  };
  const Run runs[] = {{&pinhole, Mode::Default, Compositor::Projective}, {&pinhole, Mode::Best, Compositor::Projective},
                      {&pinhole, Mode::Best, Compositor::Passes},        {&pinhole, Mode::Blend, Compositor::Projective},
                      {&pinhole, Mode::Best, Compositor::Lists},         {&xyz, Mode::Default, Compositor::Auto},
                      {&xyz, Mode::Best, Compositor::Passes},            {&xyz, Mode::Blend, Compositor::Lists}};
  for (const auto& [m, mode, comp] : runs) {
    const auto r = render_with(*m, v, mode, comp, 1);
    const std::string what = std::string(m == &xyz ? "xyz " : "") + render::to_string(mode) + " / " + render::to_string(comp);
    // The surface by its depth (the square at 1.5 m, the backdrop at 2 m), to the edge; the colours
    // away from the edges (within half a scan cell of an edge the colour image's texels blend with
    // what lies beyond, as a camera's pixels do).
    size_t wrong[3] = {0, 0, 0}, counted[3] = {0, 0, 0}, off_color = 0;
    for (int y = 0; y < v.intrinsics.h; ++y)
      for (int x = 0; x < v.intrinsics.w; ++x) {
        const int want = expected_class(x, y);
        ++counted[want];
        const float z = r.depth.at(x, y);
        const bool ok = want == 0   ? r.rgba.at(x, y, 3) == 0
                        : want == 1 ? r.rgba.at(x, y, 3) == 255 && std::abs(z - 1.5f) < 0.01f
                                    : r.rgba.at(x, y, 3) == 255 && std::abs(z - 2.0f) < 0.01f;
        wrong[want] += !ok;
        if (want > 0 && away_from_edges(x, y, 3))
          off_color += !near_color(r.rgba, x, y, want == 1 ? kWhite : kBlue, 4);
      }
    std::printf("%s: wrong pixels: %zu of %zu uncovered, %zu of %zu square, %zu of %zu backdrop\n", what.c_str(),
                wrong[0], counted[0], wrong[1], counted[1], wrong[2], counted[2]);
    EXPECT_EQ(wrong[0], 0u) << what << ": drawn beyond the samples' cells";
    EXPECT_EQ(wrong[1], 0u) << what << ": the square's own pixels";
    EXPECT_EQ(wrong[2], 0u) << what << ": the backdrop, to the grid's border and around the square";
    EXPECT_EQ(off_color, 0u) << what << ": colours away from the edges";
  }
}
