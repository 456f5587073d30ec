// A scan's vertices from its range texture: gl_VertexID is the grid sample (the element buffer
// holds each level of detail's triangles as grid sample indices, gpu_scans.cpp), a_scan the
// scan, the a_t base of its triangles with a_t < 1 and the level (one value per draw:
// baseInstance = the first tile's row, gpu_scans.h TileSlice). Back-projection as camera.h.
#include "scan_common.glsl"
#include "scan_textures.glsl"

layout(location = 0) in ivec4 a_scan;  // scan index, a_t base of the tile's triangles with a_t < 1, level

out Fragment {
  vec3 world;
  vec3 normal;
  flat int scan;
  flat int triangle_base;
} v_out;

invariant gl_Position;

void main() {
  int id = a_scan.x;
  int w = u_scans[id].info.z;
  ivec2 uv = ivec2(gl_VertexID % w, gl_VertexID / w);
  vec3 ps = drawn_point(id, uv, range_texel(id, uv));
  vec3 world = (u_scans[id].world_from_sensor * vec4(ps, 1.0)).xyz;
  v_out.world = world;
  v_out.normal = sample_normal(id, uv);
  v_out.scan = id;
  v_out.triangle_base = a_scan.y;
  gl_Position = u_frame.clip_from_world * vec4(world, 1.0);
#ifdef COLOR_CLIP
  vec4 d = color_clip_distances(id, world);
  gl_ClipDistance[0] = d.x;
  gl_ClipDistance[1] = d.y;
  gl_ClipDistance[2] = d.z;
  gl_ClipDistance[3] = d.w;
#endif
}
