// best / blend of a frame whose drawn scans are all in one group and all in their layers
// (renderer.cpp): the front, its colour and the ranking in one full-screen pass per supersample,
// instead of the front pass from the layers, the colour pass and the ranking pass with the
// g-buffer and accumulation between them. Writes what the resolve reads: g0 (front point, the z-depth of
// the surface shown) and g2 (the supersample's final colour). Defines: BEST or BLEND.
#include "scan_common.glsl"
#include "scan_textures.glsl"
#include "composite.glsl"
#include "octahedral.glsl"
#include "layer_targets.glsl"
layout(binding = 9) uniform samplerBuffer u_triangle_a_t;  // a_t per surviving triangle (scan.frag.glsl)
#include "layer_rank.glsl"

uniform int u_layer_count;  // layer k holds draw-list entry k

layout(location = 0) out vec4 f_g0;     // front point (world), z-depth
layout(location = 2) out vec4 f_color;  // linear colour of this supersample

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  LayerFront l = front_layer(px, u_layer_count);
  if (l.k < 0) discard;
  int id = u_draw_list[l.k];
  vec3 p = l.p;
  float t = l.t;
  uvec2 d = texelFetch(u_layers, ivec3(px, l.k), 0).xy;
  Front front = make_front(p, t, oct_decode(unpackSnorm2x16(d.x)), id);
  LayerRank r = rank_layers(px, front, l.ray, 0, 0, u_layer_count);
  // The colour and depth of the surface shown (DESIGN.md §4 "Best", "Blend", "Depth"): the winner's,
  // or blend's weighted means; where no fragment competes, the front fragment's, as the resolve does.
#ifdef BLEND
  vec3 c;
  if (r.sum_w >= 1e-6) {
    c = r.sum_c / r.sum_w;
    t = r.sum_wt / r.sum_w;
  } else {
    c = scan_color_at(id, reach_code_point(id, p, layer_reach_code(d)), t, false);
  }
#else
  if (r.best_id < 0) r = LayerRank(0.0, id, p, layer_reach_code(d), t, 0.0, vec3(0.0), 0.0);
  vec3 c = best_color(r);
  t = r.best_t;
#endif
  f_g0 = vec4(p, t);
  f_color = vec4(c, 1.0);
}
