// The lists compositor's second pass (DESIGN.md §5): per supersample, the fragment list sorted by
// depth (the nearest LIST_MAX kept), the front surface is its first front-facing fragment, and
// range compliance and best / blend run over the sorted list with the same weights as the other
// compositors, each scan's nearest front-facing fragment only. XRAY: every fragment front to back at u_xray_opacity, or (XRAY_COMPLEXITY) the
// number of fragments in false colour; the depth is the nearest fragment's. Defines: BEST, BLEND or XRAY [XRAY_COMPLEXITY]; LIST_MAX.
#include "scan_common.glsl"
#include "scan_textures.glsl"
#include "composite.glsl"
#include "false_color.glsl"
#include "fragment_list.glsl"

#include "view_ray.glsl"
uniform vec2 u_target_size;      // supersampled target size
uniform float u_xray_opacity;

#include "accumulation_out.glsl"  // f_accum; xray writes premultiplied colour and opacity

#if defined(XRAY)
// Xray composites back-facing fragments too, which the geometry pass's front (g0) culls: xray's
// front is the nearest fragment composited (any facing), written over g0 for the resolve's depth,
// and g0 is 0 exactly where nothing is composited (alpha 0) (fragment_lists.cpp binds it).
layout(binding = 3, rgba32f) uniform writeonly image2D u_xray_front;
#endif

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  uint node = imageLoad(u_heads, px).r;
#ifdef XRAY
  if (node == kEnd || !(node < u_capacity)) {
    imageStore(u_xray_front, px, vec4(0.0));
    discard;
  }
#endif
  if (node == kEnd) discard;
  // Insertion sort of the nearest LIST_MAX fragments by their z-depth past the near plane (the
  // node's s: fragment_list.glsl).
  float ts[LIST_MAX];  // z-depths past the near plane (s), nearest first
  uint ids[LIST_MAX];
  int n = 0;
  uint total = 0u;
  for (; node != kEnd && node < u_capacity; node = imageLoad(u_links, int(node)).x) {
    ++total;
    float t = uintBitsToFloat(imageLoad(u_nodes, int(node)).x);  // s
    if (n == LIST_MAX && !(t < ts[LIST_MAX - 1])) continue;
    int j = n < LIST_MAX ? n++ : LIST_MAX - 1;
    for (; j > 0 && ts[j - 1] > t; --j) {
      ts[j] = ts[j - 1];
      ids[j] = ids[j - 1];
    }
    ts[j] = t;
    ids[j] = node;
  }
  if (total > uint(LIST_MAX)) atomicAdd(u_truncated, 1u);
  atomicMax(u_max_fragments, total);

  // The eye ray through this supersample's centre: s along the view axis gives the point.
  ViewRay ray = view_ray(gl_FragCoord.xy / u_target_size * 2.0 - 1.0);
  vec3 eye = u_frame.eye.xyz;

#ifdef XRAY
  imageStore(u_xray_front, px, vec4(ray_point(ray, ts[0]), depth_near() + ts[0]));
  f_accum_t = 0.0;  // the resolve takes xray's depth from the front (u_xray_front)
#ifdef XRAY_COMPLEXITY
  f_accum = vec4(false_color(log2(1.0 + float(total)) / log2(1.0 + float(LIST_MAX))), 1.0);
#else
  vec3 c = vec3(0.0);
  float transmit = 1.0;
  for (int k = 0; k < n; ++k) {
    uvec4 d = imageLoad(u_nodes, int(ids[k]));
    vec2 rg = unpackHalf2x16(d.z);
    vec3 col = vec3(rg, unpackHalf2x16(d.w).x);
    c += transmit * u_xray_opacity * col;
    transmit *= 1.0 - u_xray_opacity;
  }
  f_accum = vec4(c, 1.0 - transmit);
#endif
#else
  // The front surface: the nearest front-facing fragment (as the geometry pass's, which culls
  // back faces).
  // Each scan competes with its nearest front-facing fragment only (DESIGN.md §4): scans[k] is -1
  // for a back-facing fragment or one of a scan met nearer.
  int front_k = -1, front_id = -1;
  vec3 normals[LIST_MAX];
  int scans[LIST_MAX];
  uvec2 met = uvec2(0u);  // scans 0..63 met so far, as bits; later scans by a search of scans[]
  for (int k = 0; k < n; ++k) {
    normals[k] = oct_decode(unpackSnorm2x16(imageLoad(u_nodes, int(ids[k])).y));
    vec3 q = ray_point(ray, ts[k]);
    scans[k] = -1;
    if (!(dot(normals[k], eye - q) > 0.0)) continue;
    int id = int(imageLoad(u_links, int(ids[k])).y);
    bool nearer = false;
    if (id < 64) {
      uint bit = 1u << uint(id & 31);
      nearer = (met[id >> 5] & bit) != 0u;
      met[id >> 5] |= bit;
    } else {
      for (int j = 0; j < k; ++j) nearer = nearer || scans[j] == id;
    }
    if (!nearer) scans[k] = id;
    // At equal depth the lower scan index is the front, as the geometry pass's depth test and
    // layers_front.frag.glsl keep the earlier scan (the list's order is the atomics').
    if (front_k < 0 || (ts[k] == ts[front_k] && id < front_id)) {
      front_k = k;
      front_id = id;
    }
  }
  if (front_k < 0) discard;
  Front front = make_front(ray_point(ray, ts[front_k]), depth_near() + ts[front_k], normals[front_k], front_id);
  float best_w = 0.0, sum_w = 0.0, best_t = 0.0, sum_wt = 0.0;
  int best_id = -1;
  vec3 best_c = vec3(0.0), sum_c = vec3(0.0);
  for (int k = 0; k < n; ++k) {
    int id = scans[k];
    if (id < 0) continue;
    uvec4 d = imageLoad(u_nodes, int(ids[k]));
    vec3 q = ray_point(ray, ts[k]);
    vec2 b_at = unpackHalf2x16(d.w);
    float w = competing_weight(front, id, q, normals[k], ts[k], b_at.y);
    if (!(w > 0.0)) continue;
    vec3 col = vec3(unpackHalf2x16(d.z), b_at.x);
    float t = depth_near() + ts[k];  // its z-depth: the shown surface's depth (accumulation_out.glsl)
    // Ties go to the lower scan index (DESIGN.md §4), as projective and passes, which rank scans
    // in index order: the list runs in depth order, so the index decides, not the nearer fragment.
    if (w > best_w || (w == best_w && id < best_id)) {
      best_w = w;
      best_id = id;
      best_c = col;
      best_t = t;
    }
    sum_w += w;
    sum_c += w * col;
    sum_wt += w * t;
  }
  write_accumulation(best_c, best_w, best_t, sum_c, sum_w, sum_wt);
#endif
}
