// The discontinuity test (DESIGN.md §4, tessellate.cpp): triangles touching a sample without a
// return, or stretched across a depth jump (rho >= 6), are not drawn; a_t is flat per triangle.
#include "scan_common.glsl"

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

in Vertex {
  vec3 world;
  vec3 normal;
  vec2 tex;
  float range;
  flat int scan;
} v_in[];

out Fragment {
  vec3 world;
  vec3 normal;
  vec2 tex;
  flat float a_t;
  flat int scan;
} g_out;

invariant gl_Position;

void main() {
  if (!(v_in[0].range > 0.0 && v_in[1].range > 0.0 && v_in[2].range > 0.0)) return;
  int id = v_in[0].scan;
  float longest = max(max(distance(v_in[0].world, v_in[1].world), distance(v_in[1].world, v_in[2].world)),
                      distance(v_in[2].world, v_in[0].world));
  float rbar = (v_in[0].range + v_in[1].range + v_in[2].range) / 3.0;
  float theta = u_scans[id].origin.w;
  float rho = triangle_rho(longest, rbar, theta, scan_sigma(id, rbar));
  if (!(rho < kRhoDrop)) return;
  float a_t = triangle_reliability(rho);
  for (int k = 0; k < 3; ++k) {
    g_out.world = v_in[k].world;
    g_out.normal = v_in[k].normal;
    g_out.tex = v_in[k].tex;
    g_out.a_t = a_t;
    g_out.scan = id;
    gl_Position = gl_in[k].gl_Position;
    EmitVertex();
  }
  EndPrimitive();
}
