// A scan group's texture arrays (one layer per scan; render/gpu_scans.cpp binds them).
layout(binding = 0) uniform sampler2DArray u_range;    // R32F, metres, 0 = no return
layout(binding = 1) uniform sampler2DArray u_normals;  // RGBA8 snorm, sensor axes
layout(binding = 2) uniform sampler2DArray u_rays;     // RGBA32F unit rays (xyz grids only)
layout(binding = 3) uniform sampler2DArray u_color;    // sRGB8 alpha8, mipmapped

vec3 sample_ray(int id, ivec2 uv) {
  if (u_scans[id].info.x == kXyz) return texelFetch(u_rays, ivec3(uv, u_scans[id].info.y), 0).xyz;
  return grid_ray(id, vec2(uv) + 0.5);
}

float sample_range(int id, ivec2 uv) {
  float r = texelFetch(u_range, ivec3(uv, u_scans[id].info.y), 0).r;
  return r > 0.0 ? r : 0.0;
}

// World-frame normal of a sample (estimate_normals, rotated by the sensor pose).
vec3 sample_normal(int id, ivec2 uv) {
  vec3 n = texelFetch(u_normals, ivec3(uv, u_scans[id].info.y), 0).xyz;
  return mat3(u_scans[id].world_from_sensor) * n;
}

// Linear-light colour of scan `id` at texture coordinate tc for world point q at eye depth t.
vec3 scan_color(int id, vec2 tc, vec3 q, float t) {
  return textureLod(u_color, vec3(tc, float(u_scans[id].info.y)), color_lod(id, q, t)).rgb;
}
