// Range compliance and reliability of a scan's fragment against the front surface of a pixel
// (DESIGN.md §4), shared by the passes and projective compositors so both rank alike.
layout(binding = 4) uniform sampler2D u_g0;  // front point (world), z-depth t (0 = uncovered)
layout(binding = 5) uniform sampler2D u_g1;  // front normal (world), scan index

struct Front {
  vec3 p;
  float t;
  vec3 n;
  int scan;
  float sigma;     // sigma_i(r) of the front fragment's scan
  float n_dot_v;
};

Front make_front(vec3 p, float t, vec3 n, int scan) {
  Front f;
  f.p = p;
  f.t = t;
  f.n = n;
  f.scan = scan;
  f.sigma = scan_sigma(scan, distance(u_scans[scan].origin.xyz, p));
  f.n_dot_v = dot(normalize(n), normalize(u_frame.eye.xyz - p));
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

// The terms of scan `id`'s fragment at world point q with unit normal n: (a_n, a_p, a_r, n.v).
vec4 fragment_terms(int id, vec3 q, vec3 n) {
  vec3 v = normalize(u_frame.eye.xyz - q);
  vec3 o = u_scans[id].origin.xyz;
  float r = distance(o, q);
  vec3 s = (o - q) / r;
  return vec4(normal_accuracy(dot(n, s)), pov_confidence(dot(s, v)),
              range_confidence(u_frame.view.z, scan_sigma(id, r)), dot(n, v));
}

// Range compliance of scan `id`'s fragment at q (eye z-depth t_q) with the front surface: within
// tau of it (DESIGN.md §4). Needs no normal, so callers can test it before fetching one.
bool range_compliant(Front f, int id, vec3 q, float t_q) {
  float sigma = scan_sigma(id, distance(u_scans[id].origin.xyz, q));
  float tau = range_tolerance(f.sigma, sigma, f.t, u_frame.view.x, f.n_dot_v, frame_params());
  return !(abs(t_q - f.t) > tau);
}

// w of a range-compliant fragment (unit normal n, triangle reliability a_t); -1 when back-facing.
float compliant_weight(int id, vec3 q, vec3 n, float a_t) {
  vec4 terms = fragment_terms(id, q, n);
  if (terms.w <= 0.0) return -1.0;
  return reliability(terms.x, terms.y, terms.z, a_t, frame_params());
}

// w of scan `id`'s fragment at q (unit normal n, eye z-depth t_q, triangle reliability a_t) when it
// competes with the front surface; -1 when it is back-facing or lies outside the tolerance tau.
float competing_weight(Front f, int id, vec3 q, vec3 n, float t_q, float a_t) {
  if (!range_compliant(f, id, q, t_q)) return -1.0;
  return compliant_weight(id, q, n, a_t);
}
