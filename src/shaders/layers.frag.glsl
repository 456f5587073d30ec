// The passes compositor's full-screen pass (DESIGN.md §5): a batch of scans, each drawn into its
// own layer (scan.frag.glsl PASS_LAYER: that scan's nearest front-facing fragment per supersample),
// ranked against the front surface with the weights of every compositor. Defines: BEST or BLEND.
#include "scan_common.glsl"
#include "scan_textures.glsl"
#include "composite.glsl"
#include "octahedral.glsl"

uniform int u_list_offset;  // the batch: draw-list entries [offset, offset + count)
uniform int u_list_count;
uniform int u_layer_base;  // the layer of entry u_list_offset
layout(binding = 10) uniform usampler2DArray u_layers;  // octahedral normal (snorm16 x 2), triangle
layout(binding = 11) uniform sampler2DArray u_layer_depth;  // reverse z: near / t, 0 = no fragment
uniform float u_near;

layout(binding = 9) uniform samplerBuffer u_triangle_a_t;  // a_t per surviving triangle (scan.frag.glsl)

#include "accumulation_out.glsl"

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  Front front;
  vec3 dir;
  float z_per_m;
  if (!read_front_ray(px, front, dir, z_per_m)) discard;
  vec3 eye = u_frame.eye.xyz;
  float best_w = 0.0, sum_w = 0.0;
  vec3 best_c = vec3(0.0), sum_c = vec3(0.0);
  int best_id = -1;
  vec3 best_q = vec3(0.0);
  float best_t = 0.0;
  for (int k = 0; k < u_list_count; ++k) {
    float depth = texelFetch(u_layer_depth, ivec3(px, u_layer_base + k), 0).r;
    if (!(depth > 0.0)) continue;
    float t = u_near / depth;
    int id = u_draw_list[u_list_offset + k];
    vec3 q = eye + dir * (t / z_per_m);
    if (!range_compliant(front, id, q, t)) continue;  // before the normal's unpacking
    uvec2 d = texelFetch(u_layers, ivec3(px, u_layer_base + k), 0).xy;
    float a_t = texelFetch(u_triangle_a_t, int(d.y)).r;
    float w = compliant_weight(id, q, oct_decode(unpackSnorm2x16(d.x)), a_t);
    if (!(w > 0.0)) continue;
#ifdef BEST
    if (w > best_w) {  // ties keep the earlier scan, as the depth test on w across batches
      best_w = w;
      best_id = id;
      best_q = q;
      best_t = t;
    }
#else
    vec3 col = scan_color(id, q, t);
    sum_w += w;
    sum_c += w * col;
#endif
  }
#ifdef BEST
  if (best_id >= 0) best_c = scan_color(best_id, best_q, best_t);  // the winner's colour alone
#endif
  write_accumulation(best_c, best_w, sum_c, sum_w);
}
