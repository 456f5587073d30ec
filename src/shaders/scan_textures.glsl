// A scan group's texture arrays (one layer per scan; render/gpu_scans.cpp binds them). Every
// level of detail draws grid samples (model/lod.h), so range, normals and rays have one level;
// the cells texture holds each level's cells as a mip level. Colour is the full-resolution image.
layout(binding = 0) uniform sampler2DArray u_range;    // R32F, metres, 0 = no return
layout(binding = 1) uniform sampler2DArray u_normals;  // RGBA8 snorm, sensor axes
layout(binding = 2) uniform sampler2DArray u_rays;     // RGBA32F unit rays (xyz grids only)
layout(binding = 3) uniform sampler2DArray u_color;    // sRGB8 alpha8, mipmapped
layout(binding = 8) uniform usampler2DArray u_cells;   // R16UI: bit 0 lower, bit 1 upper triangle drawn,
                                                       // bits 2..15 least a_t beneath (model/lod.h)

// The LOD level each scan is drawn at this frame (render/renderer.cpp).
layout(std430, binding = 3) readonly buffer ScanLevels { int u_scan_level[]; };

vec3 sample_ray(int id, ivec2 uv) {
  if (u_scans[id].info.x == kXyz) return texelFetch(u_rays, ivec3(uv, u_scans[id].info.y), 0).xyz;
  return grid_ray(id, vec2(uv) + 0.5);
}

float sample_range(int id, ivec2 uv) {
  float r = texelFetch(u_range, ivec3(uv, u_scans[id].info.y), 0).r;
  return r > 0.0 ? r : 0.0;
}

// Normal of a sample in sensor axes (estimate_normals) and in the world frame.
vec3 sample_normal_sensor(int id, ivec2 uv) { return texelFetch(u_normals, ivec3(uv, u_scans[id].info.y), 0).xyz; }
vec3 sample_normal(int id, ivec2 uv) { return mat3(u_scans[id].world_from_sensor) * sample_normal_sensor(id, uv); }

// Cell (u, v) of a level's corner grid: which triangles are drawn (level 0: bit 0 lower, bit 1
// upper; coarser: 3 when whole), and in bits 2..15 the least a_t of the triangles beneath it.
uint cell_triangles(int id, ivec2 uv, int level) {
  return texelFetch(u_cells, ivec3(uv, u_scans[id].info.y), level).r;
}
float cell_child_a_t(uint cell) { return float(cell >> 2) / 16383.0; }

// Linear-light colour of scan `id` at world point q (eye z-depth t): q projected into the scan's
// colour image (scan_common.glsl).
vec3 scan_color(int id, vec3 q, float t) {
  vec3 pc = (u_scans[id].color_from_world * vec4(q, 1.0)).xyz;
  vec2 tc = color_texcoord_camera(id, pc);
  return textureLod(u_color, vec3(tc, float(u_scans[id].info.y)), color_lod(id, -pc.z, t)).rgb;
}
