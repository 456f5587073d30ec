// Range compliance and reliability of a scan's fragment against the front surface of a pixel
// (DESIGN.md §4), shared by the passes and projective compositors so both rank alike.
layout(binding = 4) uniform sampler2D u_g0;  // front point (world), z-depth t (0 = uncovered)
layout(binding = 5) uniform sampler2D u_g1;  // front normal (world), scan index

struct Front {
  vec3 p;
  float t;
  float s;         // its z-depth past the near plane (depth_past_near_of: precise far from the eye too)
  vec3 n;
  int scan;
  float sigma;     // sigma_i(r) of the front fragment's scan
  float n_dot_v;
  float footprint; // tau's term of the front alone (range_tolerance_footprint), once per pixel
};

Front make_front(vec3 p, float t, vec3 n, int scan) {
  Front f;
  f.p = p;
  f.t = t;
  f.s = depth_past_near_of(p);
  f.n = n;
  f.scan = scan;
  f.sigma = scan_sigma(scan, distance(u_scans[scan].origin.xyz, p));
  f.n_dot_v = dot(normalize(n), normalize(u_frame.eye.xyz - p));
  f.footprint = range_tolerance_footprint(t, u_frame.view.x, f.n_dot_v, frame_params());
  return f;
}

bool read_front(ivec2 px, out Front f) {
  vec4 g0 = texelFetch(u_g0, px, 0);
  vec4 g1 = texelFetch(u_g1, px, 0);
  if (!(g0.w > 0.0)) return false;
  f = make_front(g0.xyz, g0.w, g1.xyz, int(g1.w + 0.5));
  return true;
}

// The front of (super)pixel px and the eye ray through it: unit direction, z-depth per metre
// along it (to turn a ray parameter into t). False where nothing is in front.
bool read_front_ray(ivec2 px, out Front f, out vec3 dir, out float z_per_m) {
  if (!read_front(px, f)) return false;
  dir = normalize(f.p - u_frame.eye.xyz);
  z_per_m = -(mat3(u_frame.view_from_world) * dir).z;
  return true;
}

// The terms (a_n, a_p, a_r, n.v) of a fragment with unit normal n, seen along unit v (towards the
// eye), whose scan's origin lies at to_scan from it (range = |to_scan|, sigma = sigma_i(range)):
// the form for callers that have these already (layer_rank.glsl).
vec4 fragment_terms_at(vec3 n, vec3 v, vec3 to_scan, float range, float sigma) {
  vec3 s = to_scan / range;
  return vec4(normal_accuracy(dot(n, s)), pov_confidence(dot(s, v)), range_confidence(u_frame.view.z, sigma), dot(n, v));
}

// The terms of scan `id`'s fragment at world point q with unit normal n: (a_n, a_p, a_r, n.v).
vec4 fragment_terms(int id, vec3 q, vec3 n) {
  vec3 to_scan = u_scans[id].origin.xyz - q;
  float r = length(to_scan);
  return fragment_terms_at(n, normalize(u_frame.eye.xyz - q), to_scan, r, scan_sigma(id, r));
}

// Range compliance with the front surface of a fragment at z-depth s_q past the near plane (the
// difference of two z-depths past it keeps its precision from far away, that of two z-depths does
// not) whose scan's range noise there is sigma: within tau of the front (DESIGN.md §4).
bool range_compliant_sigma(Front f, float sigma, float s_q) {
  return !(abs(s_q - f.s) > range_tolerance_of(f.footprint, f.sigma, sigma, frame_params()));
}

// The same for scan `id`'s fragment at q. Needs no normal, so callers can test it before fetching one.
bool range_compliant(Front f, int id, vec3 q, float s_q) {
  return range_compliant_sigma(f, scan_sigma(id, distance(u_scans[id].origin.xyz, q)), s_q);
}

// w of a range-compliant fragment (unit normal n, triangle reliability a_t); -1 when back-facing.
float compliant_weight(int id, vec3 q, vec3 n, float a_t) {
  vec4 terms = fragment_terms(id, q, n);
  if (terms.w <= 0.0) return -1.0;
  return reliability(terms.x, terms.y, terms.z, a_t, frame_params());
}

// w of scan `id`'s fragment at q (unit normal n, z-depth s_q past the near plane, triangle
// reliability a_t) when it competes with the front surface; -1 when it is back-facing or lies
// outside the tolerance tau.
float competing_weight(Front f, int id, vec3 q, vec3 n, float s_q, float a_t) {
  if (!range_compliant(f, id, q, s_q)) return -1.0;
  return compliant_weight(id, q, n, a_t);
}
