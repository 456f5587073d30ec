// The front surface from the per-scan layers (renderer.cpp: best / blend in one geometry pass when
// every drawn scan has a layer): per supersample the nearest of the scans' nearest front-facing
// fragments, written as the front pass writes it (scan.frag.glsl PASS_FRONT). Ties keep the
// earlier scan, as the front pass's depth test does.
#include "scan_common.glsl"

uniform int u_layer_count;       // layer k holds draw-list entry k
uniform mat4 u_world_from_clip;  // inverse of the frame's clip_from_world
uniform vec2 u_target_size;      // supersampled target size
layout(binding = 10) uniform usampler2DArray u_layers;  // t (0 = none), normal x, y | z, a_t (half floats)

layout(location = 0) out vec4 f_g0;  // world point, z-depth
layout(location = 1) out vec4 f_g1;  // unit normal, scan index

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  float best_t = 3.0e38;
  int best_k = -1;
  uvec4 best_d = uvec4(0u);
  for (int k = 0; k < u_layer_count; ++k) {
    uvec4 d = texelFetch(u_layers, ivec3(px, k), 0);
    float t = uintBitsToFloat(d.x);
    if (t > 0.0 && t < best_t) {
      best_t = t;
      best_k = k;
      best_d = d;
    }
  }
  if (best_k < 0) discard;
  // The point on this supersample's eye ray at z-depth t.
  vec2 ndc = gl_FragCoord.xy / u_target_size * 2.0 - 1.0;
  vec4 far = u_world_from_clip * vec4(ndc, 1e-4, 1.0);  // reverse z: about 10 m ahead, for a precise direction
  vec3 eye = u_frame.eye.xyz;
  vec3 dir = normalize(far.xyz / far.w - eye);
  float z_per_m = -(mat3(u_frame.view_from_world) * dir).z;
  f_g0 = vec4(eye + dir * (best_t / z_per_m), best_t);
  f_g1 = vec4(normalize(vec3(unpackHalf2x16(best_d.y), unpackHalf2x16(best_d.z).x)), float(u_draw_list[best_k]));
}
