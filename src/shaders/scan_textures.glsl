// A scan group's texture arrays (one layer per scan; render/gpu_scans.cpp binds them). Every
// level of detail draws grid samples (model/lod.h), so range, normals and rays have one level;
// the cells texture holds each level's cells as a mip level. Colour is the full-resolution image.
layout(binding = 0) uniform sampler2DArray u_range;    // R32F, metres, 0 = no return, < 0 moved (drawn_point)
layout(binding = 1) uniform sampler2DArray u_normals;  // RGBA8 snorm, sensor axes; w the move code / 127
layout(binding = 2) uniform sampler2DArray u_rays;     // RGBA32F unit rays (xyz grids only)
layout(binding = 3) uniform sampler2DArray u_color;    // sRGB8 alpha8, mipmapped
layout(binding = 8) uniform usampler2DArray u_cells;   // R16UI: bit 0 lower, bit 1 upper triangle drawn,
                                                       // coarser: bits 2..15 least a_t beneath (model/lod.h);
                                                       // level 0: the reach bits (cell_triangles)

// The LOD level each scan is drawn at this frame (render/renderer.cpp).
layout(std430, binding = 3) readonly buffer ScanLevels { int u_scan_level[]; };

vec3 sample_ray(int id, ivec2 uv) {
  if (is_xyz(id)) return texelFetch(u_rays, ivec3(uv, u_scans[id].info.y), 0).xyz;
  return grid_ray(id, vec2(uv) + 0.5);
}

// A sample's range texel: its range, negated when the sample is a boundary vertex that moves
// (render/gpu_scans.cpp, model/boundary.h).
float range_texel(int id, ivec2 uv) { return texelFetch(u_range, ivec3(uv, u_scans[id].info.y), 0).r; }

// The move code of a sample whose range texel is negative (drawn_point; model/boundary.h).
int sample_move_code(int id, ivec2 uv) {
  return int(round(texelFetch(u_normals, ivec3(uv, u_scans[id].info.y), 0).w * 127.0));
}
// Its move in half cells.
ivec2 move_of(int code) { return ivec2(code % 9 % 3 - 1, code % 9 / 3 - 1); }
ivec2 sample_move(int id, ivec2 uv) { return move_of(sample_move_code(id, uv)); }

// Where a scan's drawn surface has grid sample uv, whose range texel is `raw`: its own ray, or for
// a boundary vertex the ray half a cell outward (the move code in the normal's w, boundary.h), so
// that the surface reaches as far as its outermost samples' cells. Sensor axes.
vec3 drawn_point(int id, ivec2 uv, float raw) {
  if (is_xyz(id)) return sample_ray(id, uv) * abs(raw);  // a moved sample's ray is in the texture (gpu_scans.cpp)
  // One ray for both cases: on llvmpipe both sides of a branch run.
  vec2 pc = vec2(uv) + 0.5 + (raw < 0.0 ? 0.5 * vec2(sample_move(id, uv)) : vec2(0.0));
  return grid_ray(id, pc) * abs(raw);
}

// Normal of a sample in sensor axes (estimate_normals) and in the world frame.
vec3 sample_normal_sensor(int id, ivec2 uv) { return texelFetch(u_normals, ivec3(uv, u_scans[id].info.y), 0).xyz; }
vec3 sample_normal(int id, ivec2 uv) { return mat3(u_scans[id].world_from_sensor) * sample_normal_sensor(id, uv); }

// Cell (u, v) of a level's corner grid: which triangles are drawn (level 0: bit 0 lower, bit 1
// upper; coarser: 3 when whole), and coarser in bits 2..15 the least a_t of the triangles beneath
// it; at level 0 bits 3..11 say that moved vertices reach over the cell, and from where: a corner
// of its own moves (bit 7), a neighbour's triangle reaches over it (model/boundary.h
// reached_cells; render/gpu_scans.cpp).
uint cell_triangles(int id, ivec2 uv, int level) {
  return texelFetch(u_cells, ivec3(uv, u_scans[id].info.y), level).r;
}
float cell_child_a_t(uint cell) { return float(cell >> 2) / 16383.0; }

// Grid position g (cell coordinates, sample (u, v) at (u, v)) held at its moved sample's own along
// the axes it lies beyond that sample (toward: the sample's move along them, 0 along the others):
// a sample moving +1 along an axis reaches over (s, s + 1/2] there, one moving -1 over [s - 1/2, s),
// and s is the nearest whole number to g - toward / 4 over all of that and a little beyond on both
// sides (the ranking recomputes g from a point rebuilt from the depth, a little off the layer's).
vec2 held_position(vec2 g, ivec2 toward) {
  vec2 s = round(g - 0.25 * vec2(toward));
  return vec2(toward.x != 0 ? s.x : g.x, toward.y != 0 ? s.y : g.y);
}

// Whether world point q on scan `id`'s surface lies in the half cell that a moved boundary sample
// reaches beyond its own ray (drawn_point): then `toward` is the sample's move along the axes q lies
// beyond it, `held` q's grid position held at the sample's own along them (held_position), and ps
// q in sensor axes.
bool in_reach(int id, vec3 q, out vec3 ps, out vec2 held, out ivec2 toward) {
  held = vec2(0.0);
  ps = vec3(0.0);
  toward = ivec2(0);
  // An xyz grid's samples move (render/gpu_scans.cpp), but its rays have no inverse to find q's
  // grid position: its reach keeps the colour at q and the full trust.
  if (is_xyz(id)) return false;
  ps = (u_scans[id].sensor_from_world * vec4(q, 1.0)).xyz;
  vec2 g = grid_position(id, ps) - 0.5;
  if (!(g.x > -1e30)) return false;
  ivec2 last = u_scans[id].info.zw - 1;
  ivec2 s = clamp(ivec2(floor(g + 0.5)), ivec2(0), last);
  float raw = range_texel(id, s);
  // On the reach's outer rim, half a cell from its sample, the rounding may pick the sample beyond
  // (one without a return, or across a depth edge, whose own reach meets this one there): the
  // sample across the cell border is a candidate too, and the moved one nearer q's range wins, so
  // that the rim's colour does not hang on the last bit of q.
  vec2 d0 = g - vec2(s);
  ivec2 s2 = clamp(s + ivec2(step(vec2(0.49), abs(d0)) * sign(d0)), ivec2(0), last);
  if (s2 != s) {
    float raw2 = range_texel(id, s2);
    float r = length(ps);
    if (raw2 < 0.0 && (!(raw < 0.0) || abs(-raw2 - r) < abs(-raw - r))) {
      s = s2;
      raw = raw2;
    }
  }
  if (!(raw < 0.0)) return false;
  int code = sample_move_code(id, s);
  ivec2 move = move_of(code);
  vec2 d = g - vec2(s);
  bvec2 beyond = bvec2(d.x * float(move.x) > 0.0, d.y * float(move.y) > 0.0);
  // A move into one empty cell reaches its quadrant only; a border or its corner along each side.
  if (code >= 9 && !all(beyond)) return false;
  toward = ivec2(beyond.x ? move.x : 0, beyond.y ? move.y : 0);
  held = held_position(g, toward);
  return any(beyond);
}

bool in_reach(int id, vec3 q, out vec3 ps, out vec2 held) {
  ivec2 toward;
  return in_reach(id, q, ps, held, toward);
}

// The world point at grid position `held` (cell coordinates) and the range of ps (sensor axes):
// where a reach's colour is looked up (color_point, reach_code_point).
vec3 held_point(int id, vec3 ps, vec2 held) {
  return (u_scans[id].world_from_sensor * vec4(grid_ray(id, held + 0.5) * length(ps), 1.0)).xyz;
}

// What the passes' layers keep of in_reach (scan.frag.glsl PASS_LAYER), so that their ranking
// reads no scan texel: 0 where q lies in no reach, else 1 + (toward.x + 1) + 3 (toward.y + 1).
uint reach_code(int id, vec3 q) {
  vec3 ps;
  vec2 held;
  ivec2 toward;
  if (!in_reach(id, q, ps, held, toward)) return 0u;
  return uint(1 + (toward.x + 1) + 3 * (toward.y + 1));
}

// Where the colour of world point q of scan `id` with reach code `code` (reach_code) is looked up:
// color_point's held point, from q's own grid position and the code alone.
vec3 reach_code_point(int id, vec3 q, uint code) {
  if (code == 0u) return q;
  int c = int(code) - 1;
  ivec2 toward = ivec2(c % 3 - 1, c / 3 - 1);
  vec3 ps = (u_scans[id].sensor_from_world * vec4(q, 1.0)).xyz;
  return held_point(id, ps, held_position(grid_position(id, ps) - 0.5, toward));
}

bool in_reach(int id, vec3 q) {
  vec3 ps;
  vec2 held;
  return in_reach(id, q, ps, held);
}

// Where the colour of world point q on scan `id`'s surface is looked up. In a moved sample's reach
// the colour image shows what lies beyond the surface's edge (the background a silhouette stands
// against: dark seams along every edge seen from another side), so there the lookup is held at the
// sample's own grid position along the move, and the strip repeats the colour at the outermost
// samples, as a texture clamped to its edge. Everywhere else q itself.
// Whether q lies in a reach (in_reach), and where its colour is looked up (color_point) in one.
bool reach_color_point(int id, vec3 q, out vec3 color_q) {
  vec3 ps;
  vec2 held;
  color_q = q;
  if (!in_reach(id, q, ps, held)) return false;
  color_q = held_point(id, ps, held);
  return true;
}
vec3 color_point(int id, vec3 q) {
  vec3 color_q;
  reach_color_point(id, q, color_q);
  return color_q;
}

// The trust in a fragment of scan `id` as measured surface, a factor of its a_t: a moved sample's
// reach is a guess (the true edge lies anywhere within the outermost sample's cell, and at a convex
// corner the surface turns away: the reach then stands out as a fin in front of the next face), so
// it gives way to a measured surface of another scan within the range tolerance and shows where
// there is none (a silhouette against the background). DESIGN.md §4 "Reach".
const float kReachTrust = 0.2;

// Linear-light colour of scan `id` at world point q (eye z-depth t): q projected into the scan's
// colour image (scan_common.glsl), held at the sample in a moved sample's reach (color_point).
// `maybe_reach` false: q is known to lie in none (no corner of its triangle moved).
vec3 scan_color_at(int id, vec3 q, float t, bool maybe_reach) {
  if (maybe_reach) q = color_point(id, q);
  vec3 pc = (u_scans[id].color_from_world * vec4(q, 1.0)).xyz;
  vec2 tc = color_texcoord_camera(id, pc);
  return textureLod(u_color, vec3(tc, float(u_scans[id].info.y)), color_lod(id, -pc.z, t)).rgb;
}
vec3 scan_color(int id, vec3 q, float t) { return scan_color_at(id, q, t, true); }
