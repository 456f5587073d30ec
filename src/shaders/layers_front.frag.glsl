// The front surface from the per-scan layers (renderer.cpp: best / blend in one geometry pass when
// every drawn scan has a layer): per supersample the nearest of the scans' nearest front-facing
// fragments, written as the front pass writes it (scan.frag.glsl PASS_FRONT). Ties keep the
// earlier scan, as the front pass's depth test does.
#include "scan_common.glsl"
#include "octahedral.glsl"

uniform int u_layer_count;       // layer k holds draw-list entry k
uniform mat4 u_world_from_clip;  // inverse of the frame's clip_from_world
uniform vec2 u_target_size;      // supersampled target size
layout(binding = 10) uniform usampler2DArray u_layers;  // octahedral normal (snorm16 x 2), triangle
layout(binding = 11) uniform sampler2DArray u_layer_depth;  // reverse z: near / t, 0 = no fragment
uniform float u_near;

layout(location = 0) out vec4 f_g0;  // world point, z-depth
layout(location = 1) out vec4 f_g1;  // unit normal, scan index

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  float best_depth = 0.0;  // the nearest: the largest reverse-z depth
  int best_k = -1;
  for (int k = 0; k < u_layer_count; ++k) {
    float depth = texelFetch(u_layer_depth, ivec3(px, k), 0).r;
    if (depth > best_depth) {
      best_depth = depth;
      best_k = k;
    }
  }
  if (best_k < 0) discard;
  // The point on this supersample's eye ray at z-depth t.
  vec2 ndc = gl_FragCoord.xy / u_target_size * 2.0 - 1.0;
  vec4 far = u_world_from_clip * vec4(ndc, 1e-4, 1.0);  // reverse z: about 10 m ahead, for a precise direction
  vec3 eye = u_frame.eye.xyz;
  vec3 dir = normalize(far.xyz / far.w - eye);
  float z_per_m = -(mat3(u_frame.view_from_world) * dir).z;
  float t = u_near / best_depth;
  f_g0 = vec4(eye + dir * (t / z_per_m), t);
  f_g1 = vec4(oct_decode(unpackSnorm2x16(texelFetch(u_layers, ivec3(px, best_k), 0).x)), float(u_draw_list[best_k]));
}
