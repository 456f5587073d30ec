// The colour pass of default, best and blend (full screen, once per scan group): the colour of
// each covered supersample's front fragment, its world point projected into its scan's colour
// image. The geometry pass leaves colour out (scan.frag.glsl says why); best / blend use it where
// no fragment competes (DESIGN.md §4).
#include "scan_common.glsl"
#include "scan_textures.glsl"

layout(binding = 4) uniform sampler2D u_g0;  // front point (world), z-depth t (0 = uncovered)
layout(binding = 5) uniform sampler2D u_g1;  // front normal (world), scan index

uniform int u_group;  // the scan group whose textures are bound

layout(location = 0) out vec4 f_color;

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  vec4 g0 = texelFetch(u_g0, px, 0);
  if (!(g0.w > 0.0)) discard;
  int id = int(texelFetch(u_g1, px, 0).w + 0.5);
  if (u_scans[id].noise.z != float(u_group)) discard;  // another group's scan
  f_color = vec4(scan_color(id, g0.xyz, g0.w), 1.0);
}
