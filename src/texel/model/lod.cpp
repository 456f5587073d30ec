#include "texel/model/lod.h"

#include <algorithm>

#include "texel/model/reliability.h"
#include "texel/model/tessellate.h"

namespace texel {

namespace {

int corners(int n, int level) { return (n - 1) / (1 << level) + 1; }

}  // namespace

int lod_level_count(int w, int h, int max_levels) {
  int n = 1;
  while (n < max_levels && corners(w, n) >= 2 && corners(h, n) >= 2 && (w - 1) >= (1 << n) * 2 &&
         (h - 1) >= (1 << n) * 2)
    ++n;
  return n;
}

std::vector<LodLevel> build_lod(const TexelImage& s, int max_levels, const FreeSpace* free_space) {
  const int W = s.grid.w, H = s.grid.h;
  const int count = lod_level_count(W, H, max_levels);
  std::vector<LodLevel> levels(static_cast<size_t>(count));
  auto sample = [&](int u, int v) { return static_cast<uint32_t>(s.index(u, v)); };

  // Level 0: the grid's own triangles (surviving_triangles' order and split).
  {
    LodLevel& lv = levels[0];
    lv.w = W;
    lv.h = H;
    lv.cells.assign(static_cast<size_t>(W) * H, 0);
    lv.cell_min_a_t.assign(lv.cells.size(), 1.0f);
    std::vector<float> tri_a_t;
    for (int v = 0; v + 1 < H; ++v)
      for (int u = 0; u + 1 < W; ++u) {
        const uint32_t i00 = sample(u, v), i10 = sample(u + 1, v), i01 = sample(u, v + 1), i11 = sample(u + 1, v + 1);
        const bool v00 = s.valid(u, v), v10 = s.valid(u + 1, v), v01 = s.valid(u, v + 1), v11 = s.valid(u + 1, v + 1);
        unsigned bits = 0;
        float lo = 1.0f;
        auto emit = [&](uint32_t a, uint32_t b, uint32_t c, unsigned bit) {
          const double rho = triangle_rho_of(s, a, b, c, free_space);
          if (!(rho < kRhoDrop)) return;
          const float a_t = static_cast<float>(triangle_reliability(rho));
          lv.indices.insert(lv.indices.end(), {a, b, c});
          lv.a_t.push_back(a_t);
          lo = std::min(lo, a_t);
          bits |= bit;
        };
        if (v00 && v01 && v10) emit(i00, i01, i10, 1);
        if (v10 && v01 && v11) emit(i10, i01, i11, 2);
        const size_t k = static_cast<size_t>(v) * W + u;
        lv.cells[k] = pack_cell(bits, 1.0f);
        lv.cell_min_a_t[k] = lo;
      }
  }

  // Whole-ness and the two triangles of every coarser cell.
  struct Coarse {
    float a_t[2] = {0, 0};
  };
  std::vector<std::vector<Coarse>> coarse(static_cast<size_t>(count));
  for (int L = 1; L < count; ++L) {
    LodLevel& lv = levels[static_cast<size_t>(L)];
    const LodLevel& fine = levels[static_cast<size_t>(L - 1)];
    lv.step = 1 << L;
    lv.w = corners(W, L);
    lv.h = corners(H, L);
    lv.cells.assign(static_cast<size_t>(lv.w) * lv.h, 0);
    lv.cell_min_a_t.assign(lv.cells.size(), 1.0f);
    coarse[static_cast<size_t>(L)].assign(lv.cells.size(), Coarse{});
    const int st = lv.step;
    for (int v = 0; v + 1 < lv.h; ++v)
      for (int u = 0; u + 1 < lv.w; ++u) {
        bool whole = true;
        float child = 1.0f;
        for (int dv = 0; dv < 2 && whole; ++dv)
          for (int du = 0; du < 2; ++du) {
            const int cu = 2 * u + du, cv = 2 * v + dv;
            if (cu + 1 >= fine.w || cv + 1 >= fine.h) {
              whole = false;
              break;
            }
            const size_t k = static_cast<size_t>(cv) * fine.w + cu;
            if ((fine.cells[k] & 3u) != 3u) {
              whole = false;
              break;
            }
            child = std::min(child, fine.cell_min_a_t[k]);
          }
        if (!whole) continue;
        child = cell_child_a_t(pack_cell(0, child));  // as the GPU reads it
        const int u0 = u * st, v0 = v * st, u1 = u0 + st, v1 = v0 + st;
        const uint32_t tri[2][3] = {{sample(u0, v0), sample(u0, v1), sample(u1, v0)},
                                    {sample(u1, v0), sample(u0, v1), sample(u1, v1)}};
        float lo = child;
        Coarse c;
        for (int t = 0; t < 2 && whole; ++t) {
          auto p = [&](uint32_t i) { return s.point_sensor(static_cast<int>(i % W), static_cast<int>(i / W)); };
          const Vec3d a = p(tri[t][0]), b = p(tri[t][1]), d = p(tri[t][2]);
          const double longest = std::max({(a - b).norm(), (b - d).norm(), (d - a).norm()});
          const double rbar = (s.range[tri[t][0]] + s.range[tri[t][1]] + s.range[tri[t][2]]) / 3.0;
          const double rho = triangle_rho(longest, rbar, s.theta * st, s.noise.total(rbar, s.theta));
          if (!(rho < kRhoDrop)) whole = false;
          c.a_t[t] = std::min(static_cast<float>(triangle_reliability(rho)), child);
          lo = std::min(lo, c.a_t[t]);
        }
        if (!whole) continue;
        const size_t k = static_cast<size_t>(v) * lv.w + u;
        lv.cells[k] = pack_cell(3, child);
        lv.cell_min_a_t[k] = lo;
        coarse[static_cast<size_t>(L)][k] = c;
      }
  }

  // What drawing at level L draws: each grid cell's drawn level (the coarsest whole one <= L
  // above it, 0 below), the triangles of those cells, and fans along coarse edges that meet
  // finer cells.
  std::vector<int8_t> drawn_level(static_cast<size_t>(W - 1) * (H - 1));
  for (int L = 1; L < count; ++L) {
    LodLevel& out = levels[static_cast<size_t>(L)];
    std::fill(drawn_level.begin(), drawn_level.end(), 0);
    struct Whole {
      int level, u, v;
    };
    std::vector<Whole> chosen;
    // Top-down over the quadtree below each level-L cell.
    std::vector<Whole> stack;
    // Level-L cells, then in the last rows and columns they do not reach (the grid is rarely a
    // multiple of 2^L) the cells of each finer level there.
    for (int l = L; l >= 1; --l) {
      const LodLevel& lv = levels[static_cast<size_t>(l)];
      const int reach_u = l == L ? 0 : (levels[static_cast<size_t>(l + 1)].w - 1) * 2;  // in level-l cells
      const int reach_v = l == L ? 0 : (levels[static_cast<size_t>(l + 1)].h - 1) * 2;
      for (int v = 0; v + 1 < lv.h; ++v)
        for (int u = 0; u + 1 < lv.w; ++u)
          if (l == L || u >= reach_u || v >= reach_v) stack.push_back({l, u, v});
    }
    while (!stack.empty()) {
      const Whole c = stack.back();
      stack.pop_back();
      if (c.level == 0) continue;
      const LodLevel& lv = levels[static_cast<size_t>(c.level)];
      if ((lv.cells[static_cast<size_t>(c.v) * lv.w + c.u] & 3u) == 3u) {
        chosen.push_back(c);
        const int st = lv.step;
        for (int y = c.v * st; y < (c.v + 1) * st; ++y)
          for (int x = c.u * st; x < (c.u + 1) * st; ++x)
            drawn_level[static_cast<size_t>(y) * (W - 1) + x] = static_cast<int8_t>(c.level);
        continue;
      }
      for (int dv = 0; dv < 2; ++dv)
        for (int du = 0; du < 2; ++du) stack.push_back({c.level - 1, 2 * c.u + du, 2 * c.v + dv});
    }
    // Grid triangles where nothing coarser is drawn (level-0 order).
    const LodLevel& l0 = levels[0];
    size_t t0 = 0;
    for (int v = 0; v + 1 < H; ++v)
      for (int u = 0; u + 1 < W; ++u) {
        const unsigned bits = l0.cells[static_cast<size_t>(v) * W + u] & 3u;
        const bool fine = drawn_level[static_cast<size_t>(v) * (W - 1) + u] == 0;
        for (unsigned bit : {1u, 2u})
          if (bits & bit) {
            if (fine) {
              out.indices.insert(out.indices.end(), l0.indices.begin() + 3 * t0, l0.indices.begin() + 3 * t0 + 3);
              out.a_t.push_back(l0.a_t[t0]);
            }
            ++t0;
          }
      }
    // Coarse cells, and the fans that close their edges against finer neighbours.
    auto level_at = [&](int x, int y) -> int {  // drawn level of grid cell (x, y); -1 outside
      if (x < 0 || y < 0 || x >= W - 1 || y >= H - 1) return -1;
      return drawn_level[static_cast<size_t>(y) * (W - 1) + x];
    };
    for (const Whole& c : chosen) {
      const LodLevel& lv = levels[static_cast<size_t>(c.level)];
      const Coarse& co = coarse[static_cast<size_t>(c.level)][static_cast<size_t>(c.v) * lv.w + c.u];
      const int st = lv.step, u0 = c.u * st, v0 = c.v * st, u1 = u0 + st, v1 = v0 + st;
      out.indices.insert(out.indices.end(), {sample(u0, v0), sample(u0, v1), sample(u1, v0)});
      out.a_t.push_back(co.a_t[0]);
      out.indices.insert(out.indices.end(), {sample(u1, v0), sample(u0, v1), sample(u1, v1)});
      out.a_t.push_back(co.a_t[1]);
      const float seam_a_t = std::min(co.a_t[0], co.a_t[1]);
      // Each edge: start corner, direction along it, and the neighbour cell's offset across it.
      struct Edge {
        int x, y, dx, dy, nx, ny;
      };
      const Edge edges[4] = {{u0, v0, 1, 0, 0, -1}, {u0, v1, 1, 0, 0, 0}, {u0, v0, 0, 1, -1, 0}, {u1, v0, 0, 1, 0, 0}};
      for (const Edge& e : edges) {
        // Vertices of the finer neighbours on this edge (strictly inside it).
        std::vector<uint32_t> inner;
        for (int j = 1; j < st; ++j) {
          const int x = e.x + j * e.dx, y = e.y + j * e.dy;
          // The neighbour grid cells touching sample j: before and after it along the edge.
          bool vertex = false;
          for (int k : {j - 1, j}) {
            const int cx = e.x + k * e.dx + e.nx, cy = e.y + k * e.dy + e.ny;
            const int b = level_at(cx, cy);
            if (b < 0 || b >= c.level) continue;
            if (((e.dx ? x : y) % (1 << b)) == 0) vertex = true;
          }
          if (vertex && s.valid(x, y)) inner.push_back(sample(x, y));
        }
        if (inner.empty()) continue;
        const uint32_t a = sample(e.x, e.y), b = sample(e.x + st * e.dx, e.y + st * e.dy);
        for (size_t i = 0; i + 1 < inner.size(); ++i) {
          out.indices.insert(out.indices.end(), {a, inner[i], inner[i + 1]});
          out.a_t.push_back(seam_a_t);
        }
        out.indices.insert(out.indices.end(), {a, inner.back(), b});
        out.a_t.push_back(seam_a_t);
        out.seam_triangles += inner.size();
      }
    }
  }
  return levels;
}

}  // namespace texel
