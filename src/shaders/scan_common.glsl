// The scans on the GPU (src/texel/render/gpu_scans.h holds the C++ mirror of ScanGpu) and the
// camera math of src/texel/core/camera.h: sample rays, projection into the colour image.
#include "reliability.glsl"

const int kPinhole = 0;
const int kSpherical = 1;
const int kXyz = 2;

// In a passes layer, the a_t index of a triangle with a_t = 1 (scan.frag.glsl A_T_ONE); any
// other holds the fragment's reach code (scan_textures.glsl reach_code) in its top 4 bits
// (the a_t buffer holds at most 2^28 texels: render/gpu_scans.cpp).
const uint kAtOne = 0xffffffffu;
const uint kReachShift = 28u;
const uint kAtIndexMask = 0x0fffffffu;

struct ScanGpu {
  mat4 world_from_sensor;
  mat4 sensor_from_world;
  mat4 color_from_world;
  vec4 grid;      // pinhole: fx fy cx cy; spherical: az_min az_max el_min el_max
  vec4 color_k;   // fx fy cx cy of the colour image
  vec4 dist_k;    // k1 k2 k3 k4
  vec4 dist_p;    // p1 p2 1/colour_w 1/colour_h
  vec4 origin;    // depth sensor origin (world), theta
  vec4 noise;     // sigma0 sigma1, group index (its textures), the lens's fold radius (undistorted)
  vec4 id_color;  // scan-id mode colour (linear)
  ivec4 info;     // depth model, layer in its group's texture arrays, grid w, grid h
};

// A uniform block when the scans fit one (SCANS_UBO = their count; render/renderer.cpp): on
// llvmpipe every storage-block load is a per-lane gather, and the matrices read from u_scans
// made the geometry and projective passes about 2x slower than from a uniform block.
#ifdef SCANS_UBO
layout(std140, binding = 1) uniform Scans { ScanGpu u_scans[SCANS_UBO]; };
#else
layout(std430, binding = 0) readonly buffer Scans { ScanGpu u_scans[]; };
#endif
// Whether scan `id` has a spherical or an xyz grid. NO_SPHERICAL / NO_XYZ: no scan of the model has
// one (renderer.cpp), and the code for it is left out: on llvmpipe a branch costs whether it is
// taken or not (the spherical branches cost about 150 ms of a 4-sample best frame of a pinhole room).
bool is_spherical(int id) {
#ifdef NO_SPHERICAL
  return false;
#else
  return u_scans[id].info.x == kSpherical;
#endif
}
bool is_xyz(int id) {
#ifdef NO_XYZ
  return false;
#else
  return u_scans[id].info.x == kXyz;
#endif
}

// The scans drawn this frame, group by group (a group's slice starts at u_list_offset).
layout(std430, binding = 1) readonly buffer DrawList { int u_draw_list[]; };

// Everything a frame's passes share (std140; src/texel/render/frame.h FrameUniforms mirrors it).
layout(std140, binding = 0) uniform Frame {
  mat4 clip_from_world;    // at the supersampled size
  mat4 view_from_world;
  vec4 eye;                // world position of the viewer
  vec4 view;               // f_eye (output pixels), f_eye (supersampled pixels), sigma_ref, samples per axis
  vec4 rel_exp;            // alpha beta gamma delta
  vec4 rel_tau;            // k_tau c_tau, reliability term, near plane (frame_near)
  vec4 background;         // linear rgb, 1 = composite over it (window), 0 = straight alpha
  vec4 depth;              // the depth planes: near, far - near, near (far - near)
  vec4 lens;               // clip_from_camera (0,0), (1,1), (0,2), (1,2), supersampled
  vec4 origin_view;        // the render origin in camera axes: x, y, and -near - z
} u_frame;

// The model's near plane (metres; scan_select.h near_plane): the scale of a sensor's own near cut.
float frame_near() { return u_frame.rel_tau.w; }

// The depth buffer's near plane (scan_select.h depth_range: near the model when the eye is far).
float depth_near() { return u_frame.depth.x; }

// The z-depth past the near plane of reverse-z depth d = near (far - t) / (t (far - near)): to
// ~1e-7 of far - near, where t itself keeps ~1e-7 of the eye's distance.
float depth_past_near(float d) { return u_frame.depth.z * (1.0 - d) / (u_frame.depth.x + d * u_frame.depth.y); }

// The same of world point q (relative to the render origin).
float depth_past_near_of(vec3 q) {
  mat4 v = u_frame.view_from_world;
  return u_frame.origin_view.z - dot(vec3(v[0][2], v[1][2], v[2][2]), q);
}

ReliabilityParams frame_params() {
  return ReliabilityParams(u_frame.rel_exp.x, u_frame.rel_exp.y, u_frame.rel_exp.z, u_frame.rel_exp.w,
                           u_frame.rel_tau.x, u_frame.rel_tau.y);
}

// Unit ray of the sample whose centre is at continuous grid position pc = (u + 0.5, v + 0.5)
// (DepthGrid::unit_ray); xyz grids read their rays from a texture instead.
vec3 grid_ray(int id, vec2 pc) {
  vec4 g = u_scans[id].grid;
  if (is_spherical(id)) {
    float az = g.x + pc.x * (g.y - g.x) / float(u_scans[id].info.z);
    float el = g.w - pc.y * (g.w - g.z) / float(u_scans[id].info.w);
    return vec3(sin(az) * cos(el), sin(el), -cos(az) * cos(el));
  }
  return normalize(vec3((pc.x - g.z) / g.x, -(pc.y - g.w) / g.y, -1.0));
}

// Inverse of grid_ray for pinhole and spherical grids: continuous grid position of a point in
// sensor axes; x < -1e30 when it lies behind a pinhole sensor.
vec2 grid_position(int id, vec3 ps) {
  vec4 g = u_scans[id].grid;
  if (is_spherical(id)) {
    float r = length(ps);
    float el = asin(clamp(ps.y / max(r, 1e-30), -1.0, 1.0));
    float az = atan(ps.x, -ps.z);
    return vec2((az - g.x) / (g.y - g.x) * float(u_scans[id].info.z),
                (g.w - el) / (g.w - g.z) * float(u_scans[id].info.w));
  }
  if (!(-ps.z > 1e-12)) return vec2(-1e31);
  return vec2(g.x * ps.x / -ps.z + g.z, g.y * -ps.y / -ps.z + g.w);
}

// Normalised colour texture coordinate of a point pc in the colour camera's axes
// (TexelImage::color_pixel: OpenCV distortion, intrinsics); (0, 0) behind the colour camera, as
// tessellate. Every pass projects the fragment's own world point into the colour camera rather
// than interpolating per-vertex coordinates: exact for any triangle size (coarse LOD cells
// included), and no texture-coordinate varying to set up per triangle.
vec2 color_texcoord_camera(int id, vec3 pc) {
  float depth = -pc.z;
  if (!(depth > 1e-12)) return vec2(0.0);
  vec2 xy = vec2(pc.x / depth, -pc.y / depth);
  vec4 k = u_scans[id].dist_k;
  vec2 p = u_scans[id].dist_p.xy;
  float r2 = dot(xy, xy);
  float radial = 1.0 + r2 * (k.x + r2 * (k.y + r2 * (k.z + r2 * k.w)));
  xy = vec2(xy.x * radial + 2.0 * p.x * xy.x * xy.y + p.y * (r2 + 2.0 * xy.x * xy.x),
            xy.y * radial + p.x * (r2 + 2.0 * xy.y * xy.y) + 2.0 * p.y * xy.x * xy.y);
  vec4 c = u_scans[id].color_k;
  return vec2(c.x * xy.x + c.z, c.y * xy.y + c.w) * u_scans[id].dist_p.zw;
}

// Whether world point q has a colour in scan `id` (DESIGN.md §3: a texel is a range sample with a
// colour): in front of its colour camera, inside the lens's fold and inside the image. Fragments
// without one are not drawn in any pass (nor found by the projective walk), so another scan or the
// background shows there, never the image's border texel smeared beyond it.
bool scan_has_color(int id, vec3 q) {
  vec3 pc = (u_scans[id].color_from_world * vec4(q, 1.0)).xyz;
  if (!(-pc.z > 1e-12)) return false;
  if (!(length(pc.xy) < u_scans[id].noise.w * -pc.z)) return false;
  vec2 tc = color_texcoord_camera(id, pc);
  return all(greaterThanEqual(tc, vec2(0.0))) && all(lessThanEqual(tc, vec2(1.0)));
}

// Signed distances of world point q from the four planes of scan `id`'s colour frustum, >= 0
// inside (the image's left, right, top and bottom edges; in front of the camera follows from
// them). Linear in q, so a triangle clipped by them keeps exactly its part that scan_has_color
// accepts, for an undistorted colour camera; a distorted one's border is curved, so it is not
// clipped here (1) and scan_has_color runs per fragment (COLOR_TEST).
vec4 color_clip_distances(int id, vec3 q) {
  if (any(notEqual(u_scans[id].dist_k, vec4(0.0))) || any(notEqual(u_scans[id].dist_p.xy, vec2(0.0)))) return vec4(1.0);
  vec3 pc = (u_scans[id].color_from_world * vec4(q, 1.0)).xyz;
  float depth = -pc.z;
  vec4 c = u_scans[id].color_k;
  float u = (c.x * pc.x + c.z * depth) * u_scans[id].dist_p.z;   // tc.x * depth
  float v = (-c.y * pc.y + c.w * depth) * u_scans[id].dist_p.w;  // tc.y * depth
  return vec4(u, depth - u, v, depth - v);
}

// Mip level of the colour texture for a point at colour-camera depth zc and eye z-depth t_eye:
// colour texels per eye (sub)pixel. The same analytic choice in every compositor, so they sample
// the same level.
float color_lod(int id, float zc, float t_eye) {
  float texels = (t_eye / u_frame.view.y) / (max(zc, 1e-9) / u_scans[id].color_k.y);
  return log2(max(texels, 1e-9));
}

float scan_sigma(int id, float r) {
  return range_sigma(u_scans[id].noise.x, u_scans[id].noise.y, r, u_scans[id].origin.w);
}
