// Fragments of the scans' triangles. One file, five passes chosen by #define:
//   PASS_DIRECT (DIRECT_MODE 0 default, 1 scan-id, 2 reliability): a plain z-buffer; scan-id and
//     reliability write their colour, default leaves it to the colour pass (color.frag.glsl);
//   PASS_FRONT: the front surface for best / blend (back-facing fragments culled, DESIGN.md §4);
//   PASS_LAYER: the passes compositor's second pass over the geometry, one scan per layer (its
//     nearest front-facing fragment: back faces discarded, the layer's own depth test);
//   PASS_LIST: every fragment into the per-pixel fragment lists (the lists compositor, xray).
#include "scan_common.glsl"
#include "scan_textures.glsl"
#include "composite.glsl"
#include "false_color.glsl"
#ifdef PASS_LIST
#include "fragment_list.glsl"
#endif
#ifdef PASS_LAYER
#include "octahedral.glsl"
#endif

in Fragment {
  vec3 world;
  vec3 normal;
  flat int scan;
  flat int triangle_base;
} f_in;

// a_t of the triangle (DESIGN.md §4), computed at upload. A_T_ONE: the draw holds triangles with
// a_t = 1 only (gpu_scans.h TileSlice), nearly all of them, and reads no gl_PrimitiveID, which
// llvmpipe makes costly (frame.h draw_group_a_t). Else the a_t buffer holds the triangle's:
// gl_PrimitiveID counts the triangles of this scan's draw (it restarts with each draw of a
// multi-draw). A buffer texture rather than an SSBO: storage blocks may be capped small (128 MiB
// on llvmpipe), texture buffers hold far more texels, so many scans fit.
// A triangle with a moved corner (render/gpu_scans.cpp) has its a_t stored negated, and only such a
// triangle's fragments may lie in a reach (scan_textures.glsl in_reach).
#ifdef A_T_ONE
float triangle_a_t_signed() { return 1.0; }
uint triangle_a_t_index() { return kAtOne; }
#else
layout(binding = 9) uniform samplerBuffer u_triangle_a_t;
float triangle_a_t_signed() { return texelFetch(u_triangle_a_t, f_in.triangle_base + gl_PrimitiveID).r; }
uint triangle_a_t_index() { return uint(f_in.triangle_base + gl_PrimitiveID); }
#endif
float triangle_a_t() { return abs(triangle_a_t_signed()); }

#if defined(PASS_LIST)
// No colour output: the fragment goes into its pixel's list.
#elif defined(PASS_LAYER)
layout(location = 0) out uvec2 f_layer;  // octahedral normal (snorm16 x 2), a_t's index (kAtOne: 1)
                                         // with the reach code (scan_common.glsl kReachShift)
#else
layout(location = 0) out vec4 f_g0;  // world point, z-depth
layout(location = 1) out vec4 f_g1;  // unit normal, scan index
#if defined(PASS_DIRECT) && DIRECT_MODE != 0
layout(location = 2) out vec4 f_g2;  // linear colour of this fragment
#endif
// Default and the front pass write no colour: on llvmpipe a trilinear sRGB fetch per fragment of
// sub-pixel triangles (shaded in 4x4 blocks) cost about 40 % of the frame. The colour pass fetches
// it once per covered (super)sample, for the front fragment only.
#endif

void main() {
  int id = f_in.scan;
  vec3 q = f_in.world;
  vec3 n = normalize(f_in.normal);
  float s = depth_past_near_of(q);  // precise far from the eye too (view_ray.glsl)
  float t = depth_near() + s;
#ifdef COLOR_TEST
  if (!scan_has_color(id, q)) discard;
#endif
#if defined(PASS_LIST)
  // The sort reads no scan textures (fragment_lists.cpp): the reach's trust goes into the a_t kept.
  float a_t = triangle_a_t_signed();
  bool reach = false;
  vec3 color_q = q;
  if (a_t < 0.0) reach = reach_color_point(id, q, color_q);  // a branch: && on a call is evaluated whole (llvmpipe)
  list_append(ivec2(gl_FragCoord.xy), s, n, scan_color_at(id, color_q, t, false),
              abs(a_t) * (reach ? kReachTrust : 1.0), id);
#elif defined(PASS_LAYER)
  // Every scan's fragments are shaded here (each layer has its own depth test), so a fragment
  // writes 12 bytes: the depth (depth_past_near) and this; a_t is fetched by the ranking, for
  // the fragments that comply.
  if (dot(n, u_frame.eye.xyz - q) <= 0.0) discard;  // back-facing, as in the front pass
  uint a_t_index = triangle_a_t_index();
#ifndef A_T_ONE
  // Whether the fragment lies in a reach, and which way: the ranking then reads no scan texel.
  if (triangle_a_t_signed() < 0.0) a_t_index |= reach_code(id, q) << kReachShift;
#endif
  f_layer = uvec2(packSnorm2x16(oct_encode(n)), a_t_index);
#else
#ifdef PASS_FRONT
  if (dot(n, u_frame.eye.xyz - q) <= 0.0) discard;  // back-facing: n.v <= 0
#endif
#if defined(PASS_DIRECT) && DIRECT_MODE == 1
  f_g2 = vec4(u_scans[id].id_color.rgb, 1.0);
#elif defined(PASS_DIRECT) && DIRECT_MODE == 2
  vec4 terms = fragment_terms(id, q, n);
  int term = int(u_frame.rel_tau.z + 0.5);
  // The a_t the ranking uses: in a reach, scaled by its trust (DESIGN.md §4 "Reach").
  float a_t = triangle_a_t_signed();
  if (a_t < 0.0) a_t = in_reach(id, q) ? -a_t * kReachTrust : -a_t;
  float value = term == 1 ? terms.x : term == 2 ? terms.y : term == 3 ? terms.z : term == 4 ? a_t
              : reliability(terms.x, terms.y, terms.z, a_t, frame_params());
  f_g2 = vec4(false_color(value), 1.0);
#endif
  f_g0 = vec4(q, t);
  f_g1 = vec4(n, float(id));
#endif
}
