// Per-pixel fragment lists (DESIGN.md §5, the `lists` compositor): a node per fragment in a
// buffer object, allocated with an atomic counter, chained from a head-pointer image. The nodes
// are read and written as image buffers rather than storage blocks: drivers may cap a storage
// block far below the buffer sizes lists need (128 MiB on llvmpipe), buffer textures much less so. A node holds what
// ranking needs: the z-depth past the near plane s (depth_past_near_of), the interpolated normal (octahedral snorm16), linear colour and a_t
// (half floats), the scan and the next node. The world point is rebuilt from s on the eye ray.
layout(binding = 0, offset = 0) uniform atomic_uint u_node_count;
layout(binding = 0, r32ui) uniform coherent uimage2D u_heads;  // 0xffffffff = empty
layout(binding = 1, rgba32ui) uniform coherent uimageBuffer u_nodes;  // s, normal, rg, b + a_t
layout(binding = 2, rg32ui) uniform coherent uimageBuffer u_links;    // next, scan
// Written by the sort: supersamples with more fragments than LIST_MAX, most fragments in one.
layout(std430, binding = 6) buffer ListStats { uint u_truncated; uint u_max_fragments; };
uniform uint u_capacity;

const uint kEnd = 0xffffffffu;

#include "octahedral.glsl"


// Appends a fragment to pixel px's list; false when the node buffer is full (the counter still
// counts, so the frame knows how many nodes it needed).
bool list_append(ivec2 px, float s, vec3 n, vec3 c, float a_t, int scan) {
  uint i = atomicCounterIncrement(u_node_count);
  if (i >= u_capacity) return false;
  uint next = imageAtomicExchange(u_heads, px, i);
  imageStore(u_nodes, int(i), uvec4(floatBitsToUint(s), packSnorm2x16(oct_encode(n)), packHalf2x16(c.rg),
                                    packHalf2x16(vec2(c.b, a_t))));
  imageStore(u_links, int(i), uvec4(next, uint(scan), 0u, 0u));
  return true;
}
