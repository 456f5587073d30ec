// The eye ray through a supersample's centre (ndc: its normalised device x, y), for full-screen
// passes that turn a depth back into a point. The point is rebuilt from where the ray crosses the
// near plane, taken in camera axes relative to the render origin, and not from the eye: a far
// eye's position keeps only ~1e-7 of its distance (1 cm from 100 km), and the near plane hugs the
// model (scan_select.h depth_range). Needs scan_common.glsl's Frame block.
struct ViewRay {
  vec3 base;      // the ray's point at the near plane (world, relative to the render origin)
  vec3 dir;       // unit world direction
  float z_per_m;  // z-depth per metre along it
};

ViewRay view_ray(vec2 ndc) {
  vec2 xy = (ndc + u_frame.lens.zw) / u_frame.lens.xy;  // x / -z and y / -z in camera axes
  vec3 d = vec3(xy, -1.0);
  mat3 world_from_view = transpose(mat3(u_frame.view_from_world));
  ViewRay r;
  r.base = world_from_view * vec3(depth_near() * xy - u_frame.origin_view.xy, u_frame.origin_view.z);
  float len = length(d);
  r.dir = world_from_view * (d / len);
  r.z_per_m = 1.0 / len;
  return r;
}

// The ray's point at z-depth s past the near plane (depth_past_near).
vec3 ray_point(ViewRay r, float s) { return r.base + r.dir * (s / r.z_per_m); }
