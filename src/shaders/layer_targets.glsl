// The passes compositor's per-scan layers as its full-screen passes read them (scan.frag.glsl
// PASS_LAYER writes them: each drawn scan's nearest front-facing fragment per supersample,
// reverse-z depth), and the eye ray of a supersample. Needs scan_common.glsl and
// octahedral.glsl.
layout(binding = 10) uniform usampler2DArray u_layers;  // octahedral normal (snorm16 x 2), triangle
layout(binding = 11) uniform sampler2DArray u_layer_depth;  // reverse z (depth_past_near), 0 = no fragment
#include "view_ray.glsl"
uniform vec2 u_target_size;      // supersampled target size

// The layer in [base, base + count) nearest the eye at px (the largest reverse-z depth; ties keep
// the earlier layer, as a depth test would), -1 where none has a fragment.
int nearest_layer(ivec2 px, int base, int count, out float best_depth) {
  best_depth = 0.0;
  int best_k = -1;
  for (int k = 0; k < count; ++k) {
    float depth = texelFetch(u_layer_depth, ivec3(px, base + k), 0).r;
    if (depth > best_depth) {
      best_depth = depth;
      best_k = base + k;
    }
  }
  return best_k;
}

vec3 layer_normal(ivec2 px, int layer) {
  return oct_decode(unpackSnorm2x16(texelFetch(u_layers, ivec3(px, layer), 0).x));
}

// The reach code a layer texel holds (scan_common.glsl kReachShift; 0: in no reach).
uint layer_reach_code(uvec2 d) { return d.y == kAtOne ? 0u : d.y >> kReachShift; }

// This supersample's eye ray (view_ray.glsl: to turn a layer's depth into a point).
ViewRay eye_ray() { return view_ray(gl_FragCoord.xy / u_target_size * 2.0 - 1.0); }

// The front of supersample px among the layers [0, count) (layer k = draw-list entry k): its
// layer (-1 where no layer has a fragment), point and z-depth, and the eye ray.
struct LayerFront {
  int k;
  vec3 p;
  float t;
  ViewRay ray;
};

LayerFront front_layer(ivec2 px, int count) {
  LayerFront f;
  float depth;
  f.k = nearest_layer(px, 0, count, depth);
  f.ray = eye_ray();
  float s = depth_past_near(depth);
  f.t = depth_near() + s;
  f.p = ray_point(f.ray, s);
  return f;
}
