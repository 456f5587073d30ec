// The projective compositor (DESIGN.md §5): the front point p of each (sub)pixel is projected into
// every scan of this group, as into a shadow map. Scan i competes at p when its own tessellated
// surface there (the triangle of the same cell split that p falls in, drawable by the same
// discontinuity test) crosses the eye ray within tau of the front. Its normal, colour coordinate
// and a_t come from that triangle, interpolated as the rasterizer would (3D barycentrics); its
// colour from the crossing point q projected into its colour image, as every pass does.
// Defines: BEST or BLEND. Pinhole and spherical grids (xyz groups use the passes path).
// Every supersample is searched on its own, as passes rasterizes it (a pass at pixel rate, removed
// in session 13, was faster only while it approximated: docs/PERFORMANCE.md "Pixel-rate compositing").
#include "scan_common.glsl"
#include "scan_textures.glsl"
#include "composite.glsl"

uniform int u_list_offset;
uniform int u_list_count;

#include "accumulation_out.glsl"

// What this group's scans add up to at the (sub)pixel.
float g_best_w = 0.0, g_sum_w = 0.0;
float g_best_t = 0.0, g_sum_wt = 0.0;  // the depth of the surface shown (accumulation_out.glsl)
vec3 g_best_c = vec3(0.0), g_sum_c = vec3(0.0);

// The walk's ray starts at the window's near end, just before the front point, not at the eye: a
// far eye's position keeps only ~1e-7 of its distance (1 cm from 100 km), the front point that of
// the model. Its z-depth past the near plane (a crossing at ray parameter s lies at g_s0 + s
// z_per_m), and the rounding of a crossing's s (the scale of the sensor coordinates it is computed from).
float g_s0 = 0.0;
float g_s_eps = 0.0;

// Where the eye ray (eye_s + s dir_s, sensor axes; eye_s its walk's origin) crosses the triangle ps
// (sensor points): false when the ray runs parallel or the crossing lies outside.
bool cross_points(vec3 ps[3], vec3 eye_s, vec3 dir_s, out vec3 bary, out float s) {
  vec3 e1 = ps[1] - ps[0], e2 = ps[2] - ps[0];
  vec3 nrm = cross(e1, e2);
  float denom = dot(nrm, dir_s);
  if (abs(denom) < 1e-20) return false;
  s = dot(nrm, ps[0] - eye_s) / denom;
  vec3 d = eye_s + s * dir_s - ps[0];
  float d11 = dot(e1, e1), d12 = dot(e1, e2), d22 = dot(e2, e2);
  float dq1 = dot(d, e1), dq2 = dot(d, e2);
  float det = d11 * d22 - d12 * d12;
  float b1 = (d22 * dq1 - d12 * dq2) / det, b2 = (d11 * dq2 - d12 * dq1) / det;
  bary = vec3(1.0 - b1 - b2, b1, b2);
  // A little past the edges: the DDA finds the cell from the crossing's grid position, whose float
  // error (about 1e-6 of the grid's size) would otherwise lose crossings on the cell's border. A
  // crossing counted in both triangles of an edge is dropped by walk_scan (same ray parameter).
  const float kEdge = 1e-4;
  return all(greaterThanEqual(bary, vec3(-kEdge)));
}

// One crossing of the eye ray with scan `id`'s drawn triangle, the nearest not yet ruled out:
// true when it decides the scan's vote (DESIGN.md §4: each scan competes with its nearest
// front-facing fragment), which is then added to this group's sums (best: kept when it beats the
// best so far); false when it is back-facing or has no colour (the passes' fragments would not be
// drawn) and the walk goes on. `moved`: a corner of the triangle moved (drawn_point), so the
// crossing may lie in its reach.
bool consider(int id, Front front, vec3 origin, vec3 dir, float z_per_m, ivec2 c[3], vec3 ps[3], float r[3],
              vec3 bary, float s, int drawn, float child_a_t, bool moved) {
  vec3 q = origin + s * dir;
  float s_q = g_s0 + s * z_per_m;
  // Beyond tau: so is every crossing after it (before the normal's fetches).
  if (!range_compliant(front, id, q, s_q)) return true;
#if defined(COLOR_TEST) || defined(COLOR_CLIP)
  if (!scan_has_color(id, q)) return false;  // as the passes' fragments (clipped, or scan.frag.glsl)
#endif
  vec3 n = normalize(mat3(u_scans[id].world_from_sensor) *
                     (bary.x * sample_normal_sensor(id, c[0]) + bary.y * sample_normal_sensor(id, c[1]) +
                      bary.z * sample_normal_sensor(id, c[2])));
  if (dot(n, u_frame.eye.xyz - q) <= 0.0) return false;  // back-facing, as the passes' layers
  // The cell bits already hold the discontinuity test (at this level's pitch); rho gives a_t.
  float longest = max(max(distance(ps[0], ps[1]), distance(ps[1], ps[2])), distance(ps[2], ps[0]));
  float rbar = (r[0] + r[1] + r[2]) / 3.0;
  float rho = triangle_rho(longest, rbar, u_scans[id].origin.w * float(1 << drawn), scan_sigma(id, rbar));
  // In a reach: its trust, and the colour held at the sample (scan_textures.glsl), found once.
  bool reach = false;
  vec3 color_q = q;
  if (moved) reach = reach_color_point(id, q, color_q);
  float a_t = min(triangle_reliability(rho), child_a_t) * (reach ? kReachTrust : 1.0);
  float w = compliant_weight(id, q, n, a_t);
  if (!(w > 0.0)) return true;
#ifdef BEST
  if (!(w > g_best_w)) return true;  // ties keep the lower scan index
#endif
  float t = depth_near() + s_q;
  vec3 col = scan_color_at(id, color_q, t, false);
  g_best_w = w;
  g_best_c = col;
  g_best_t = t;
  g_sum_w += w;
  g_sum_c += w * col;
  g_sum_wt += w * t;
  return true;
}

// Depth (sensor z) of grid sample uv of a pinhole scan; 0 without a return, negative when the
// sample moves (drawn_point).
float corner_z(int id, ivec2 uv) { return range_texel(id, uv) * -grid_ray(id, vec2(uv) + 0.5).z; }

// The corners of a cell of a level's corner grid, 0 (u, v), 1 (u, v + 1), 2 (u + 1, v), 3 (u + 1,
// v + 1), `step` grid samples apart: their samples, ranges, drawn points (boundary vertices moved
// outward, as scan.vert.glsl draws them) and the samples' own points (a triangle's a_t is theirs,
// as tessellate computes it). Sensor axes.
struct CellCorners {
  ivec2 uv[4];
  float r[4];
  vec3 p[4];
  vec3 own[4];
  bool moved;
};

// The same for a cell none of whose corners moves (level 0 without the reach bit).
CellCorners plain_cell_corners(int id, ivec2 base) {
  CellCorners k;
  k.uv = ivec2[4](base, base + ivec2(0, 1), base + ivec2(1, 0), base + ivec2(1, 1));
  k.moved = false;
  for (int j = 0; j < 4; ++j) {
    k.r[j] = abs(range_texel(id, k.uv[j]));
    k.own[j] = sample_ray(id, k.uv[j]) * k.r[j];
    k.p[j] = k.own[j];
  }
  return k;
}

CellCorners cell_corners(int id, ivec2 base, int step) {
  CellCorners k;
  k.uv = ivec2[4](base, base + ivec2(0, step), base + ivec2(step, 0), base + ivec2(step, step));
  k.moved = false;
  for (int j = 0; j < 4; ++j) {
    float raw = range_texel(id, k.uv[j]);
    k.r[j] = abs(raw);
    k.own[j] = sample_ray(id, k.uv[j]) * k.r[j];
    k.p[j] = k.own[j];
    // Branches, not selects (nor && on a call): llvmpipe evaluates both sides of a select.
    if (raw < 0.0) {
      k.p[j] = grid_ray(id, vec2(k.uv[j]) + 0.5 + 0.5 * vec2(sample_move(id, k.uv[j]))) * k.r[j];
      k.moved = true;
    }
  }
  return k;
}

// Triangle `tri` of a cell: 0 the corners 0, 1, 2; 1 the corners 2, 1, 3. Picked with constant
// indices: an array indexed by a variable goes to scratch memory, which made llvmpipe's walk 2x
// slower.
#define TRI_A(tri, arr) ((tri) == 0 ? (arr)[0] : (arr)[2])
#define TRI_B(tri, arr) ((arr)[1])
#define TRI_C(tri, arr) ((tri) == 0 ? (arr)[2] : (arr)[3])

// Where the eye ray crosses triangle `tri` of cell k, for ray parameters in [s_lo, s_hi] and
// pinhole sensor depths in [z_lo, z_hi]; with `located`, only a crossing over the grid box
// [box_lo, box_hi] (cell coordinates: a grid position minus 0.5) counts.
bool cross_cell(int id, CellCorners k, int tri, vec3 eye_s, vec3 dir_s, float s_lo, float s_hi, float z_lo,
                float z_hi, bool located, vec2 box_lo, vec2 box_hi, out float s, out vec3 bary) {
  if (!(TRI_A(tri, k.r) > 0.0 && TRI_B(tri, k.r) > 0.0 && TRI_C(tri, k.r) > 0.0)) return false;
  vec3 ps[3] = vec3[3](TRI_A(tri, k.p), TRI_B(tri, k.p), TRI_C(tri, k.p));
  if (!is_spherical(id)) {
    float zmin = -max(max(ps[0].z, ps[1].z), ps[2].z), zmax = -min(min(ps[0].z, ps[1].z), ps[2].z);
    if (zmax < z_lo || zmin > z_hi) return false;
  }
  if (!cross_points(ps, eye_s, dir_s, bary, s)) return false;
  if (s < s_lo || s > s_hi) return false;
  if (located) {
    // Spherical grids are walked in straight pieces: a crossing a little off the walked cell counts.
    float tol = is_spherical(id) ? 0.1 : 1e-3;
    vec2 g = grid_position(id, eye_s + s * dir_s) - 0.5;
    if (any(lessThan(g, box_lo - tol)) || any(greaterThan(g, box_hi + tol))) return false;
  }
  return true;
}

bool consider_cell(int id, Front front, vec3 origin, vec3 dir, float z_per_m, CellCorners k, int tri, vec3 bary,
                   float s, int drawn, float child_a_t) {
  ivec2 c[3] = ivec2[3](TRI_A(tri, k.uv), TRI_B(tri, k.uv), TRI_C(tri, k.uv));
  vec3 own[3] = vec3[3](TRI_A(tri, k.own), TRI_B(tri, k.own), TRI_C(tri, k.own));
  float r[3] = float[3](TRI_A(tri, k.r), TRI_B(tri, k.r), TRI_C(tri, k.r));
  // The triangle's own corners, not the cell's: passes asks about a reach where one of them moved.
  bool moved = k.moved && (TRI_A(tri, k.p) != own[0] || TRI_B(tri, k.p) != own[1] || TRI_C(tri, k.p) != own[2]);
  return consider(id, front, origin, dir, z_per_m, c, own, r, bary, s, drawn, child_a_t, moved);
}

// The level a cell of level 0 is drawn at (the coarsest whole cell at or below `level`) and that
// cell's bits; -1 when nothing is drawn there.
int drawn_level(int id, ivec2 cell, int level, out uint bits) {
  ivec2 size0 = u_scans[id].info.zw;
  for (int l = level; l >= 0; --l) {
    int step = 1 << l;
    ivec2 size = (size0 - 1) / step + 1;  // the level's corner grid
    ivec2 cl = cell / step;
    if (any(greaterThan(cl, size - 2))) continue;  // beyond the level's whole cells
    bits = cell_triangles(id, cl, l);
    if (l > 0 && (bits & 3u) != 3u) continue;  // not whole: drawn finer
    return (bits & 3u) == 0u ? -1 : l;
  }
  bits = 0u;
  return -1;
}

// The nearest crossing after ray parameter `after` of the eye ray with a drawn triangle over a cell
// of level 0 that moved boundary vertices may reach over (model/boundary.h reached_cells), or one
// just outside the grid: among its own triangles and those of the neighbours in `mask` (bit
// (dx + 1) + 3 (dy + 1)), each at the level it is drawn at, only crossings over the cell itself.
struct Crossing {
  float s;        // < 0: none
  vec3 bary;
  int tri;
  int level;      // the level its triangle is drawn at
  float child_a_t;
  CellCorners k;  // its cell's corners
};

// c, or the nearest crossing past `after` of the eye ray with cell k's drawn triangles (`bits`,
// drawn at level l) when nearer; with `located`, only crossings over [box_lo, box_hi] (cross_cell).
// A crossing at `after` (within rounding) was considered already, or lies on a shared edge.
void nearer_crossing(int id, CellCorners k, uint bits, int l, vec3 eye_s, vec3 dir_s, float s_lo, float s_hi,
                     float z_lo, float z_hi, bool located, vec2 box_lo, vec2 box_hi, float after, inout Crossing c) {
  for (int tri = 0; tri < 2; ++tri) {
    if ((bits & (1u << tri)) == 0u) continue;
    float s;
    vec3 bary;
    if (!cross_cell(id, k, tri, eye_s, dir_s, s_lo, s_hi, z_lo, z_hi, located, box_lo, box_hi, s, bary)) continue;
    if (s <= after + 1e-5 * abs(after) + g_s_eps || !(c.s < 0.0 || s < c.s)) continue;
    c.s = s;
    c.bary = bary;
    c.tri = tri;
    c.level = l;
    c.child_a_t = l == 0 ? 1.0 : cell_child_a_t(bits);
    c.k = k;
  }
}

Crossing nearest_reached(int id, int level, ivec2 cell, uint mask, vec3 eye_s, vec3 dir_s, float s_lo, float s_hi,
                         float z_lo, float z_hi, float after) {
  ivec2 size0 = u_scans[id].info.zw;
  Crossing c;
  c.s = -1.0;
  mask |= 1u << 4;
  for (int n = 0; n < 9; ++n) {
    if ((mask & (1u << n)) == 0u) continue;
    ivec2 nc = cell + ivec2(n % 3 - 1, n / 3 - 1);
    if (any(lessThan(nc, ivec2(0))) || any(greaterThan(nc, size0 - 2))) continue;
    uint bits;
    int l = drawn_level(id, nc, level, bits);
    if (l < 0) continue;
    int step = 1 << l;
    // A coarse cell met from two neighbours gives the same crossing again, not nearer.
    CellCorners k = cell_corners(id, (nc / step) * step, step);
    nearer_crossing(id, k, bits, l, eye_s, dir_s, s_lo, s_hi, z_lo, z_hi, true, vec2(cell), vec2(cell + 1), after, c);
  }
  return c;
}

// The crossings of the eye ray with scan `id`'s drawn triangles for ray parameters in [s_lo,
// s_hi], the range-compliance window around the front, nearest first, until one decides the
// scan's vote (consider): the fragment the passes compositor keeps in this scan's layer at this
// (sub)pixel. The walk runs along the ray, so cells come nearest first; a cell's two triangles
// are taken in the order of their crossings.
// The window's segment, projected into the scan's grid, is walked cell by cell (a 2D DDA at level
// 0, exact for pinhole grids, whose triangles project onto the grid's cells; spherical grids in
// four straight pieces); each cell is looked up at the level it is drawn at (the coarsest whole
// cell at or below the scan's level), and a coarse cell met again is not counted twice. On pinhole
// grids a triangle whose corners' depths all miss the ray's depths over the cell is not intersected
// (a triangle's depths lie between its corners'). Where boundary vertices move outward (model/
// boundary.h), triangles reach over neighbouring cells: such a cell is searched with its
// neighbours (nearest_reached), and every cell counts only the crossings over itself.
const int kMaxCells = 96;  // per scan and (sub)pixel; a longer window is cut

void walk_scan(int id, Front front, vec3 origin, vec3 dir, float z_per_m, float s_lo, float s_hi) {
  int level = u_scan_level[id];
  mat4 sensor_from_world = u_scans[id].sensor_from_world;
  vec3 eye_s = (sensor_from_world * vec4(origin, 1.0)).xyz;
  g_s_eps = 1e-5 * length(eye_s);
  vec3 dir_s = mat3(sensor_from_world) * dir;
  bool spherical = is_spherical(id);
  float inv_za = 0.0, inv_zb = 0.0;  // pinhole: 1 / depth at the window's ends (1 / depth is linear on the grid)
  if (!spherical) {
    // Keep the part in front of the pinhole sensor.
    float za = -(eye_s.z + s_lo * dir_s.z), zb = -(eye_s.z + s_hi * dir_s.z);
    float kNear = 0.1 * frame_near();
    if (za < kNear && zb < kNear) return;
    if (za < kNear) s_lo += (kNear - za) / (zb - za) * (s_hi - s_lo);
    else if (zb < kNear) s_hi -= (kNear - zb) / (za - zb) * (s_hi - s_lo);
    inv_za = 1.0 / -(eye_s.z + s_lo * dir_s.z);
    inv_zb = 1.0 / -(eye_s.z + s_hi * dir_s.z);
  }
  ivec2 size0 = u_scans[id].info.zw;
  int pieces = spherical ? 4 : 1;
  ivec3 last = ivec3(-1);
  float last_s = -3.0e38;  // the last crossing considered (none yet: below every s, g_s_eps included)
  bool stay = false;    // the step considered a crossing in this cell: search it again
  int visited = 0;
  ivec2 zc_cell = ivec2(-1000000);
  vec4 zc = vec4(0.0);
  vec2 ga = grid_position(id, eye_s + s_lo * dir_s) - 0.5;
  for (int piece = 0; piece < pieces; ++piece) {
    float s_b = mix(s_lo, s_hi, float(piece + 1) / float(pieces));
    vec2 gb = grid_position(id, eye_s + s_b * dir_s) - 0.5;
    vec2 d = gb - ga;
    if (spherical && abs(d.x) > 0.5 * float(size0.x)) {  // across the azimuth seam: not walked
      ga = gb;
      continue;
    }
    ivec2 cell = ivec2(floor(ga)), end = ivec2(floor(gb));
    ivec2 stp = ivec2(sign(d));
    vec2 t_delta = vec2(d.x != 0.0 ? abs(1.0 / d.x) : 1e30, d.y != 0.0 ? abs(1.0 / d.y) : 1e30);
    vec2 frac_a = ga - floor(ga);
    vec2 t_max = vec2(d.x > 0.0 ? (1.0 - frac_a.x) * t_delta.x : d.x < 0.0 ? frac_a.x * t_delta.x : 1e30,
                      d.y > 0.0 ? (1.0 - frac_a.y) * t_delta.y : d.y < 0.0 ? frac_a.y * t_delta.y : 1e30);
    float t_in = 0.0;
    for (; visited < kMaxCells; ++visited) {
      float t_out = min(min(t_max.x, t_max.y), 1.0);
      bool inside = all(greaterThanEqual(cell, ivec2(0))) && all(lessThanEqual(cell, size0 - 2));
      // Cells just outside the grid are reached by the moved border vertices.
      bool reached = !inside && all(greaterThanEqual(cell, ivec2(-1))) && all(lessThanEqual(cell, size0 - 1));
      uint mask = 0x1ffu;  // reached: the neighbours whose triangles reach over it (nearest_reached)
      // The ray's depth over this fine cell (pinhole).
      float z_lo = 0.0, z_hi = 3.0e38;
      if (!spherical) {
        float z0 = 1.0 / mix(inv_za, inv_zb, t_in), z1 = 1.0 / mix(inv_za, inv_zb, t_out);
        float slack = 1e-4 * max(z0, z1) + 1e-6;
        z_lo = min(z0, z1) - slack;
        z_hi = max(z0, z1) + slack;
      }
      if (inside && level == 0 && !spherical) {
        // Full resolution: a cell whose corners' depths all miss the ray's depths over it is
        // skipped before its drawn bits and triangles are looked at; one with a moved corner
        // (a negative depth) is searched with its neighbours.
        // Corner depths (u, v), (u, v + 1), (u + 1, v), (u + 1, v + 1); the two shared with the
        // previous cell are kept.
        ivec2 moved = cell - zc_cell;
        if (moved == ivec2(0, 0)) {
          // The same cell again (stay): its depths are kept.
        } else if (moved == ivec2(1, 0)) zc = vec4(zc.zw, corner_z(id, cell + ivec2(1, 0)), corner_z(id, cell + ivec2(1, 1)));
        else if (moved == ivec2(-1, 0)) zc = vec4(corner_z(id, cell), corner_z(id, cell + ivec2(0, 1)), zc.xy);
        else if (moved == ivec2(0, 1)) zc = vec4(zc.y, corner_z(id, cell + ivec2(0, 1)), zc.w, corner_z(id, cell + ivec2(1, 1)));
        else if (moved == ivec2(0, -1)) zc = vec4(corner_z(id, cell), zc.x, corner_z(id, cell + ivec2(1, 0)), zc.z);
        else zc = vec4(corner_z(id, cell), corner_z(id, cell + ivec2(0, 1)), corner_z(id, cell + ivec2(1, 0)),
                       corner_z(id, cell + ivec2(1, 1)));
        zc_cell = cell;
        if (any(lessThan(zc, vec4(0.0)))) {
          reached = true;
          inside = false;
          mask = cell_triangles(id, cell, 0) >> 3;
        } else {
          float zmin = min(min(zc.x, zc.y), min(zc.z, zc.w)), zmax = max(max(zc.x, zc.y), max(zc.z, zc.w));
          inside = !(zmax < z_lo || zmin > z_hi);
        }
      } else if (inside) {
        uint bits0 = cell_triangles(id, cell, 0);
        if ((bits0 >> 3) != 0u) {
          reached = true;
          inside = false;
          mask = bits0 >> 3;
        }
      }
      // The nearest crossing over this cell after the last one considered: one consider() call
      // per step (its code inlined once: on llvmpipe the walk's speed follows its code's size),
      // and the walk stays in the cell until none is left.
      Crossing c;
      c.s = -1.0;
      if (reached) {
        c = nearest_reached(id, level, cell, mask, eye_s, dir_s, s_lo, s_hi, z_lo, z_hi, last_s);
      } else if (inside) {
        uint bits;
        int l = drawn_level(id, cell, level, bits);
        int step = 1 << max(l, 0);
        ivec3 key = ivec3(cell / step, l);
        // A coarse cell is searched at the first fine cell it is met in, for all of its extent
        // (the ray's depths over the fine cell do not bound it); its crossings beyond its extent,
        // where a moved corner takes it, count over the cells they lie on.
        if (l >= 0 && (key != last || stay)) {
          last = key;
          ivec2 base = key.xy * step;
          // No corner of an unreached cell of level 0 moves.
          CellCorners k = l == 0 ? plain_cell_corners(id, base) : cell_corners(id, base, step);
          float zl = l == 0 ? z_lo : 0.0, zh = l == 0 ? z_hi : 3.0e38;
          nearer_crossing(id, k, bits, l, eye_s, dir_s, s_lo, s_hi, zl, zh, k.moved, vec2(base), vec2(base + step), last_s, c);
        }
      }
      stay = c.s >= 0.0;
      if (stay) {
        last_s = c.s;
        if (consider_cell(id, front, origin, dir, z_per_m, c.k, c.tri, c.bary, c.s, c.level, c.child_a_t)) return;
        --visited;  // the same cell again, after this crossing: not another cell of the window
        continue;
      }
      if (cell == end) break;
      if (t_max.x < t_max.y) {
        t_max.x += t_delta.x;
        cell.x += stp.x;
      } else {
        t_max.y += t_delta.y;
        cell.y += stp.y;
      }
      t_in = t_out;
      if (t_in > 1.0 + 1e-6) break;
    }
    ga = gb;
  }
}

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  Front front;
  vec3 dir;
  float z_per_m;
  if (!read_front_ray(px, front, dir, z_per_m)) discard;
  for (int k = 0; k < u_list_count; ++k) {
    int id = u_draw_list[u_list_offset + k];
    // The window: |t - t_front| <= tau (DESIGN.md §4), tau taken with this scan's noise at the
    // window's far end (noise grows with range); range_compliant decides each crossing exactly.
    // Nothing front-facing lies nearer than the front, so the window opens just before it.
    float r_p = distance(u_scans[id].origin.xyz, front.p);
    float tau = range_tolerance_of(front.footprint, front.sigma, scan_sigma(id, r_p), frame_params());
    tau = range_tolerance_of(front.footprint, front.sigma, scan_sigma(id, r_p + tau / z_per_m), frame_params());
    float margin = 1e-3 * tau + 1e-6 * r_p;
    float lo = -0.05 * tau / z_per_m - margin, hi = (tau * 1.01) / z_per_m + margin;  // ray parameters from the front
    g_s0 = front.s + lo * z_per_m;
    walk_scan(id, front, front.p + lo * dir, dir, z_per_m, 0.0, hi - lo);
  }
  write_accumulation(g_best_c, g_best_w, g_best_t, g_sum_c, g_sum_w, g_sum_wt);
}
