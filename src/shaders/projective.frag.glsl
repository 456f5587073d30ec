// The projective compositor (DESIGN.md §5): the front point p of each (sub)pixel is projected into
// every scan of this group, as into a shadow map. Scan i competes at p when its own tessellated
// surface there (the triangle of the same cell split that p falls in, drawable by the same
// discontinuity test) crosses the eye ray within tau of the front. Its normal, colour coordinate
// and a_t come from that triangle, interpolated as the rasterizer would (3D barycentrics); its
// colour from the crossing point q projected into its colour image, as every pass does.
// Defines: BEST or BLEND. Pinhole and spherical grids (xyz groups use the passes path).
// blend with supersampling (docs/PERFORMANCE.md "Pixel-rate compositing") runs twice per group:
// PIXEL_PASS at the output size, once per pixel whose S x S front samples lie on one continuous
// surface (the search and w at their mean point, the colour fetched at each sample's front point
// moved by the crossing's offset), writing w < 0 where they do not or where a scan's coverage
// begins or ends inside the pixel; then per supersample with USE_PIXEL_RESULT, which copies the
// pixel's result where there is one and searches only the others (edges, silhouettes, seams).
#include "scan_common.glsl"
#include "scan_textures.glsl"
#include "composite.glsl"

uniform int u_list_offset;
uniform int u_list_count;
#if defined(PIXEL_PASS) || defined(USE_PIXEL_RESULT)
uniform int u_ss;  // supersamples per axis
#endif
#ifdef USE_PIXEL_RESULT
layout(binding = 10) uniform sampler2D u_pixel;  // the pixel pass's result; w < 0: not uniform
#endif

#include "accumulation_out.glsl"

// Scan `id`'s triangle under the point ps (sensor axes) when drawn at LOD `level`: the coarsest whole cell at or below
// that level containing p (model/lod.h), split as tessellate.cpp splits cells, (u,v)-(u,v+1)-(u+1,v)
// and (u+1,v)-(u,v+1)-(u+1,v+1); corners c[] in grid samples. Returns false where the geometry
// pass draws no triangle (the fans along coarse edges are slivers and not looked up).
bool scan_triangle(int id, int level, vec3 ps, out ivec2 c[3], out float child_a_t, out int drawn_level) {
  vec2 g0 = grid_position(id, ps) - 0.5;  // grid sample (u, v) sits at integer g0
  ivec2 size0 = u_scans[id].info.zw;
  for (int l = level; l >= 0; --l) {
    int step = 1 << l;
    vec2 g = g0 / float(step);
    ivec2 size = (size0 - 1) / step + 1;  // the level's corner grid
    if (!(g.x >= 0.0 && g.y >= 0.0 && g.x <= float(size.x - 1) && g.y <= float(size.y - 1))) continue;
    ivec2 cell = min(ivec2(floor(g)), size - 2);
    vec2 f = g - vec2(cell);
    bool lower = f.x + f.y <= 1.0;
    uint bits = cell_triangles(id, cell, l);
    if (l > 0 && (bits & 3u) != 3u) continue;  // not whole: drawn finer
    if ((bits & (lower ? 1u : 2u)) == 0u) return false;
    child_a_t = cell_child_a_t(bits);
    drawn_level = l;
    if (lower) {
      c[0] = cell;
      c[1] = cell + ivec2(0, 1);
      c[2] = cell + ivec2(1, 0);
    } else {
      c[0] = cell + ivec2(1, 0);
      c[1] = cell + ivec2(0, 1);
      c[2] = cell + ivec2(1, 1);
    }
    for (int j = 0; j < 3; ++j) c[j] *= step;
    return true;
  }
  return false;
}

#ifdef PIXEL_PASS
vec3 g_sub_p[16];  // the supersamples' front points (world)
int g_subs = 0;

// The pixel's front as one sample: every supersample covered, their z-depths within two pixel
// footprints plus 3 sigma of the range noise of each other (one surface; which scan is in front
// flips between overlapping scans from sample to sample, so that is not asked).
bool pixel_front(ivec2 pixel, out Front f) {
  ivec2 base = pixel * u_ss;
  vec3 p_sum = vec3(0.0), n_sum = vec3(0.0);
  float t_sum = 0.0, t_lo = 3.0e38, t_hi = 0.0;
  for (int y = 0; y < u_ss; ++y)
    for (int x = 0; x < u_ss; ++x) {
      vec4 a = texelFetch(u_g0, base + ivec2(x, y), 0), b = texelFetch(u_g1, base + ivec2(x, y), 0);
      if (!(a.w > 0.0)) return false;
      g_sub_p[g_subs++] = a.xyz;
      p_sum += a.xyz;
      n_sum += b.xyz;
      t_sum += a.w;
      t_lo = min(t_lo, a.w);
      t_hi = max(t_hi, a.w);
    }
  float count = float(u_ss * u_ss);
  f = make_front(p_sum / count, t_sum / count, normalize(n_sum), int(texelFetch(u_g1, base, 0).w + 0.5));
  float footprint = f.t / (u_frame.view.x * max(abs(f.n_dot_v), cos(80.0 * kDeg)));
  return t_hi - t_lo <= 2.0 * footprint + 3.0 * f.sigma;
}
#endif

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  Front front;
#ifdef PIXEL_PASS
  if (!pixel_front(px, front)) {
    f_accum = vec4(0.0, 0.0, 0.0, -1.0);
    return;
  }
#else
#ifdef USE_PIXEL_RESULT
  vec4 shared_result = texelFetch(u_pixel, px / u_ss, 0);
  if (shared_result.w >= 0.0) {
    write_accumulation(shared_result.rgb, shared_result.w, shared_result.rgb, shared_result.w);
    return;
  }
#endif
  if (!read_front(px, front)) discard;
#endif
  vec3 eye = u_frame.eye.xyz;
  vec3 dir = normalize(front.p - eye);
  // z-depth per metre along the eye ray, to turn a ray parameter into t.
  float z_per_m = -(mat3(u_frame.view_from_world) * dir).z;
  float best_w = 0.0, sum_w = 0.0;
  vec3 best_c = vec3(0.0), sum_c = vec3(0.0);
  for (int k = 0; k < u_list_count; ++k) {
    int id = u_draw_list[u_list_offset + k];
    int level = u_scan_level[id];
    // The triangle the eye ray crosses near p, as the rasterizer would draw it: start with the
    // triangle under p (p lies on the front scan's surface, which can differ from this scan's by
    // up to tau, so its projection may fall in a neighbouring cell), intersect the eye ray with
    // that triangle's plane at q, and accept when q lies inside the triangle; otherwise look
    // again under q. A plane crossing outside its triangle is not this scan's surface.
    // The search runs in the scan's sensor axes (one transform of the eye ray per scan, none per
    // step; the ray parameter s is the same in both frames, the map being affine).
    mat4 sensor_from_world = u_scans[id].sensor_from_world;
    vec3 eye_s = (sensor_from_world * vec4(eye, 1.0)).xyz;
    vec3 dir_s = mat3(sensor_from_world) * dir;
    ivec2 c[3];
    vec3 ps[3];
    float r[3];
    vec3 bary;
    float s, child_a_t;
    vec3 plane_n, plane_p;  // the crossed triangle's plane (sensor axes)
    int drawn;
    bool found = false, first_drawn = false;
    vec3 probe = (sensor_from_world * vec4(front.p, 1.0)).xyz;
    for (int iter = 0; iter < 3 && !found; ++iter) {
      if (!scan_triangle(id, level, probe, c, child_a_t, drawn)) break;
      first_drawn = true;
      bool valid = true;
      for (int j = 0; j < 3; ++j) {
        r[j] = sample_range(id, c[j]);
        valid = valid && r[j] > 0.0;
        ps[j] = sample_ray(id, c[j]) * r[j];
      }
      if (!valid) break;
      vec3 e1 = ps[1] - ps[0], e2 = ps[2] - ps[0];
      vec3 nrm = cross(e1, e2);
      float denom = dot(nrm, dir_s);
      if (abs(denom) < 1e-20) break;
      s = dot(nrm, ps[0] - eye_s) / denom;
      vec3 qs = eye_s + s * dir_s;
      // Barycentrics of q (in the plane).
      vec3 d = qs - ps[0];
      float d11 = dot(e1, e1), d12 = dot(e1, e2), d22 = dot(e2, e2);
      float dq1 = dot(d, e1), dq2 = dot(d, e2);
      float det = d11 * d22 - d12 * d12;
      float b1 = (d22 * dq1 - d12 * dq2) / det, b2 = (d11 * dq2 - d12 * dq1) / det;
      bary = vec3(1.0 - b1 - b2, b1, b2);
      const float kEdge = -0.02;  // a little slack for rounding on shared edges
      found = all(greaterThanEqual(bary, vec3(kEdge)));
      probe = qs;
      plane_n = nrm;
      plane_p = ps[0];
    }
#ifdef PIXEL_PASS
    // This scan's coverage may begin inside the pixel: a drawn triangle under a sample's front
    // point where there is none under the mean one. The pixel is then left to the supersamples.
    if (!found && !first_drawn)
      for (int i = 0; i < g_subs; ++i) {
        ivec2 cc[3];
        float a_t_i;
        int level_i;
        if (scan_triangle(id, level, (sensor_from_world * vec4(g_sub_p[i], 1.0)).xyz, cc, a_t_i, level_i)) {
          f_accum = vec4(0.0, 0.0, 0.0, -1.0);
          return;
        }
      }
#endif
    if (!found) continue;
    vec3 q = eye + s * dir;
    float t_q = s * z_per_m;
    if (!range_compliant(front, id, q, t_q)) continue;  // before the normal's fetches
    vec3 n = normalize(mat3(u_scans[id].world_from_sensor) *
                       (bary.x * sample_normal_sensor(id, c[0]) + bary.y * sample_normal_sensor(id, c[1]) +
                        bary.z * sample_normal_sensor(id, c[2])));
    // The cell bits already hold the discontinuity test (at this level's pitch); rho gives a_t.
    float longest = max(max(distance(ps[0], ps[1]), distance(ps[1], ps[2])), distance(ps[2], ps[0]));
    float rbar = (r[0] + r[1] + r[2]) / 3.0;
    float rho = triangle_rho(longest, rbar, u_scans[id].origin.w * float(1 << drawn), scan_sigma(id, rbar));
    float a_t = min(triangle_reliability(rho), child_a_t);
    float w = compliant_weight(id, q, n, a_t);
    if (!(w > 0.0)) continue;
#ifdef PIXEL_PASS
    // ... or end inside it: no drawn triangle under a sample's front point moved by q - p (the
    // crossing's offset from the mean front point; no extrapolation of a noisy triangle's plane).
    vec3 shift = q - front.p;
    for (int i = 0; i < g_subs; ++i) {
      vec3 qi = (sensor_from_world * vec4(g_sub_p[i] + shift, 1.0)).xyz;
      ivec2 cc[3];
      float a_t_i;
      int level_i;
      if (!scan_triangle(id, level, qi, cc, a_t_i, level_i)) {
        f_accum = vec4(0.0, 0.0, 0.0, -1.0);
        return;
      }
    }
#endif
#ifdef BEST
    if (!(w > best_w)) continue;  // ties keep the lower scan index
#endif
#ifdef PIXEL_PASS
    // Colour as the supersamples would fetch it, at each one's front point moved by q - p (the
    // search and w are the pixel's; texture detail inside the pixel is kept).
    vec3 col = vec3(0.0);
    for (int i = 0; i < g_subs; ++i) {
      vec3 qi = g_sub_p[i] + shift;
      col += scan_color(id, qi, -(u_frame.view_from_world * vec4(qi, 1.0)).z);
    }
    col /= float(g_subs);
#else
    vec3 col = scan_color(id, q, t_q);
#endif
    best_w = w;
    best_c = col;
    sum_w += w;
    sum_c += w * col;
  }
#ifdef PIXEL_PASS
  f_accum = vec4(sum_c, sum_w);
#else
  write_accumulation(best_c, best_w, sum_c, sum_w);
#endif
}
