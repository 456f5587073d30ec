// A scan's vertices from its range texture: gl_VertexID is the grid sample, gl_InstanceID picks
// the scan from this group's slice of the draw list. Back-projection as camera.h.
#include "scan_common.glsl"
#include "scan_textures.glsl"

uniform int u_list_offset;

out Vertex {
  vec3 world;
  vec3 normal;
  vec2 tex;
  float range;  // 0 = no return
  flat int scan;
} v_out;

invariant gl_Position;

void main() {
  int id = u_draw_list[u_list_offset + gl_InstanceID];
  int w = u_scans[id].info.z;
  ivec2 uv = ivec2(gl_VertexID % w, gl_VertexID / w);
  float r = sample_range(id, uv);
  vec3 ps = sample_ray(id, uv) * r;
  vec3 world = (u_scans[id].world_from_sensor * vec4(ps, 1.0)).xyz;
  v_out.world = world;
  v_out.normal = sample_normal(id, uv);
  v_out.tex = color_texcoord(id, ps);
  v_out.range = r;
  v_out.scan = id;
  gl_Position = u_frame.clip_from_world * vec4(world, 1.0);
}
