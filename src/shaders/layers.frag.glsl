// The passes compositor's full-screen pass (DESIGN.md §5): a batch of scans, each drawn into its
// own layer (scan.frag.glsl PASS_LAYER: that scan's nearest front-facing fragment per supersample),
// ranked against the front surface into the accumulation target. Defines: BEST or BLEND.
#include "scan_common.glsl"
#include "scan_textures.glsl"
#include "composite.glsl"
#include "octahedral.glsl"
#include "layer_targets.glsl"
layout(binding = 9) uniform samplerBuffer u_triangle_a_t;  // a_t per surviving triangle (scan.frag.glsl)
#include "layer_rank.glsl"

uniform int u_list_offset;  // the batch: draw-list entries [offset, offset + count)
uniform int u_list_count;
uniform int u_layer_base;  // the layer of entry u_list_offset

#include "accumulation_out.glsl"

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  Front front;
  if (!read_front(px, front)) discard;
  LayerRank r = rank_layers(px, front, eye_ray(), u_list_offset, u_layer_base, u_list_count);
  vec3 best_c = vec3(0.0);
  if (r.best_id >= 0) best_c = best_color(r);  // the winner's colour alone
  write_accumulation(best_c, r.best_w, r.best_t, r.sum_c, r.sum_w, r.sum_wt);
}
