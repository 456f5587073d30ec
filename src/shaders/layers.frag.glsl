// The passes compositor's full-screen pass (DESIGN.md §5): a batch of scans, each drawn into its
// own layer (scan.frag.glsl PASS_LAYER: that scan's nearest front-facing fragment per supersample),
// ranked against the front surface with the weights of every compositor. Defines: BEST or BLEND.
#include "scan_common.glsl"
#include "scan_textures.glsl"
#include "composite.glsl"

uniform int u_list_offset;  // the batch: draw-list entries [offset, offset + count)
uniform int u_list_count;
uniform int u_layer_base;  // the layer of entry u_list_offset
layout(binding = 10) uniform usampler2DArray u_layers;  // t (0 = none), normal x, y | z, a_t (half floats)

#include "accumulation_out.glsl"

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  Front front;
  if (!read_front(px, front)) discard;
  vec3 eye = u_frame.eye.xyz;
  vec3 dir = normalize(front.p - eye);
  float z_per_m = -(mat3(u_frame.view_from_world) * dir).z;  // z-depth per metre along the ray
  float best_w = 0.0, sum_w = 0.0;
  vec3 best_c = vec3(0.0), sum_c = vec3(0.0);
  for (int k = 0; k < u_list_count; ++k) {
    uvec4 d = texelFetch(u_layers, ivec3(px, u_layer_base + k), 0);
    float t = uintBitsToFloat(d.x);
    if (!(t > 0.0)) continue;
    int id = u_draw_list[u_list_offset + k];
    vec3 q = eye + dir * (t / z_per_m);
    if (!range_compliant(front, id, q, t)) continue;  // before the normal's unpacking
    vec2 zt = unpackHalf2x16(d.z);
    float w = compliant_weight(id, q, normalize(vec3(unpackHalf2x16(d.y), zt.x)), zt.y);
    if (!(w > 0.0)) continue;
    vec3 col = scan_color(id, q, t);
    if (w > best_w) {  // ties keep the earlier scan, as the depth test on w across batches
      best_w = w;
      best_c = col;
    }
    sum_w += w;
    sum_c += w * col;
  }
  write_accumulation(best_c, best_w, sum_c, sum_w);
}
