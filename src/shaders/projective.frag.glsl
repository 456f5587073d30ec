// The projective compositor (DESIGN.md §5): the front point p of each (sub)pixel is projected into
// every scan of this group, as into a shadow map. Scan i competes at p when its own tessellated
// surface there (the triangle of the same cell split that p falls in, drawable by the same
// discontinuity test) crosses the eye ray within tau of the front. Its normal, colour coordinate
// and a_t come from that triangle, interpolated as the rasterizer would (3D barycentrics); its
// colour from the crossing point q projected into its colour image, as every pass does.
// Defines: BEST or BLEND. Pinhole and spherical grids (xyz groups use the passes path).
#include "scan_common.glsl"
#include "scan_textures.glsl"
#include "composite.glsl"

uniform int u_list_offset;
uniform int u_list_count;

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

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  Front front;
  if (!read_front(px, front)) discard;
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
    int drawn;
    bool found = false;
    vec3 probe = (sensor_from_world * vec4(front.p, 1.0)).xyz;
    for (int iter = 0; iter < 3 && !found; ++iter) {
      if (!scan_triangle(id, level, probe, c, child_a_t, drawn)) break;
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
    }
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
#ifdef BEST
    if (!(w > best_w)) continue;  // ties keep the lower scan index
#endif
    vec3 col = scan_color(id, q, t_q);
    best_w = w;
    best_c = col;
    sum_w += w;
    sum_c += w * col;
  }
  write_accumulation(best_c, best_w, sum_c, sum_w);
}
