// Reliability of a fragment (DESIGN.md §4): the GLSL twin of src/texel/model/reliability.h,
// function by function. tests/render/reliability_gltest pins the two together.
const float kPi = 3.14159265358979323846;
const float kDeg = kPi / 180.0;
const float kRhoDrop = 6.0;  // rho >= 6: the triangle is not drawn

struct ReliabilityParams {
  float alpha, beta, gamma, delta;  // exponents of a_n, a_p, a_r, a_t
  float k_tau, c_tau;               // range compliance
};

// Written out rather than GLSL's smoothstep, whose result is undefined for e0 >= e1.
float rel_smoothstep(float e0, float e1, float x) {
  float t = clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// sigma_i(r) = sigma0 + sigma1 r^2 + r theta / sqrt(12) (RangeNoise::total).
float range_sigma(float sigma0, float sigma1, float r, float theta) {
  return sigma0 + sigma1 * r * r + r * theta / sqrt(12.0);
}

// acos on [0, 1] to ~1e-7 (Abramowitz & Stegun 4.4.46): the built-in acos of some drivers
// (llvmpipe) is off by ~2e-4 rad, which a_n's 10-degree ramp amplifies past the 1e-4 pin.
float rel_acos01(float x) {
  float p = -0.0012624911;
  p = p * x + 0.0066700901;
  p = p * x - 0.0170881256;
  p = p * x + 0.0308918810;
  p = p * x - 0.0501743046;
  p = p * x + 0.0889789874;
  p = p * x - 0.2145988016;
  p = p * x + 1.5707963050;
  return sqrt(1.0 - x) * p;
}

// a_n = (n.s)(1 - smoothstep(70 deg, 80 deg, acos(n.s))).
float normal_accuracy(float n_dot_s) {
  float c = clamp(n_dot_s, -1.0, 1.0);
  if (c <= 0.0) return 0.0;
  return c * (1.0 - rel_smoothstep(70.0 * kDeg, 80.0 * kDeg, rel_acos01(c)));
}

// a_p = max(0, s.v).
float pov_confidence(float s_dot_v) { return max(0.0, s_dot_v); }

// a_r = clamp(sigma_ref / sigma_i(r), 0, 1).
float range_confidence(float sigma_ref, float sigma) { return clamp(sigma_ref / sigma, 0.0, 1.0); }

// rho = (L - 3 sigma_i(rbar)) / (sqrt(2) F), F = rbar theta.
float triangle_rho(float longest_edge, float rbar, float theta, float sigma_rbar) {
  float f = rbar * theta;
  return (longest_edge - 3.0 * sigma_rbar) / (sqrt(2.0) * f);
}

// a_t = 1 - smoothstep(3, 6, rho).
float triangle_reliability(float rho) { return 1.0 - rel_smoothstep(3.0, 6.0, rho); }

// x^e with an exponent of 0 coded as a factor of 1 (pow(0, 0) is undefined in GLSL).
float powe(float x, float e) { return e == 0.0 ? 1.0 : pow(max(x, 0.0), e); }

// w = a_n^alpha a_p^beta a_r^gamma a_t^delta.
float reliability(float a_n, float a_p, float a_r, float a_t, ReliabilityParams p) {
  return powe(a_n, p.alpha) * powe(a_p, p.beta) * powe(a_r, p.gamma) * powe(a_t, p.delta);
}

// tau = k_tau sqrt(sf^2 + sg^2) + c_tau t_front / (f_eye max(|n.v|, cos 80 deg)), in two parts:
// the second is the front's alone, the same for every fragment that competes with it.
float range_tolerance_footprint(float t_front, float f_eye, float n_dot_v, ReliabilityParams p) {
  return p.c_tau * (t_front / (f_eye * max(abs(n_dot_v), cos(80.0 * kDeg))));
}
float range_tolerance_of(float footprint, float sigma_front, float sigma_frag, ReliabilityParams p) {
  return p.k_tau * sqrt(sigma_front * sigma_front + sigma_frag * sigma_frag) + footprint;
}
float range_tolerance(float sigma_front, float sigma_frag, float t_front, float f_eye, float n_dot_v,
                      ReliabilityParams p) {
  return range_tolerance_of(range_tolerance_footprint(t_front, f_eye, n_dot_v, p), sigma_front, sigma_frag, p);
}
