// The front surface from the per-scan layers (renderer.cpp: best / blend in one geometry pass when
// every drawn scan has a layer, the scans in several groups): per supersample the nearest of the
// scans' nearest front-facing fragments, written as the front pass writes it (scan.frag.glsl
// PASS_FRONT). Ties keep the earlier scan, as the front pass's depth test does.
#include "scan_common.glsl"
#include "octahedral.glsl"
#include "layer_targets.glsl"

uniform int u_layer_count;  // layer k holds draw-list entry k

layout(location = 0) out vec4 f_g0;  // world point, z-depth
layout(location = 1) out vec4 f_g1;  // unit normal, scan index

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  LayerFront l = front_layer(px, u_layer_count);
  if (l.k < 0) discard;
  f_g0 = vec4(l.p, l.t);
  f_g1 = vec4(layer_normal(px, l.k), float(u_draw_list[l.k]));
}
