// The eye ray through a supersample's centre (ndc: its normalised device x, y), for full-screen
// passes that turn a z-depth back into a point. Taken in camera axes and rotated into the world:
// the difference of two world points loses its precision when the eye is far from the render
// origin (a telephoto view from 2 km away). Needs scan_common.glsl's Frame block.
uniform mat4 u_view_from_clip;  // inverse of the frame's clip_from_camera

// dir: unit world direction; z_per_m: z-depth per metre along it.
void view_ray(vec2 ndc, out vec3 dir, out float z_per_m) {
  vec4 p = u_view_from_clip * vec4(ndc, 1.0, 1.0);  // on the near plane (reverse z)
  vec3 d = normalize(p.xyz / p.w);
  dir = transpose(mat3(u_frame.view_from_world)) * d;
  z_per_m = -d.z;
}
