#pragma once
// Reliability of a fragment (DESIGN.md §4): the CPU reference. src/shaders/reliability.glsl
// holds the same functions in GLSL; tests/render/reliability_gltest pins them together.
#include <cmath>

#include "texel/model/texel_image.h"

namespace texel {

struct ReliabilityParams {
  double alpha = 1;   // exponent of normal accuracy a_n
  double beta = 8;    // exponent of point-of-view confidence a_p
  double gamma = 1;   // exponent of range confidence a_r
  double delta = 1;   // exponent of triangle reliability a_t
  double k_tau = 3;   // range compliance: noise multiple
  double c_tau = 2;   // range compliance: eye-pixel footprint multiple
};

inline double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// a_n = (n.s)(1 - smoothstep(70 deg, 80 deg, acos(n.s))).
inline double normal_accuracy(double n_dot_s) {
  const double c = std::clamp(n_dot_s, -1.0, 1.0);
  if (c <= 0) return 0;
  return c * (1 - smoothstep(70 * kDeg, 80 * kDeg, std::acos(c)));
}

// a_p = max(0, s.v).
inline double pov_confidence(double s_dot_v) { return std::max(0.0, s_dot_v); }

// a_r = clamp(sigma_ref / sigma_i(r), 0, 1).
inline double range_confidence(double sigma_ref, double sigma) {
  return std::clamp(sigma_ref / sigma, 0.0, 1.0);
}

// rho = (L - 3 sigma_i(rbar)) / (sqrt(2) F), F = rbar theta.
inline double triangle_rho(double longest_edge, double rbar, double theta, double sigma_rbar) {
  const double f = rbar * theta;
  return (longest_edge - 3 * sigma_rbar) / (std::sqrt(2.0) * f);
}

// a_t = 1 - smoothstep(3, 6, rho); rho >= 6 means the triangle is not drawn.
inline double triangle_reliability(double rho) { return 1 - smoothstep(3, 6, rho); }
constexpr double kRhoDrop = 6.0;

// x^e with an exponent of 0 coded as a factor of 1 (pow(0, 0) is undefined in GLSL).
inline double powe(double x, double e) { return e == 0 ? 1.0 : std::pow(std::max(x, 0.0), e); }

// w = a_n^alpha a_p^beta a_r^gamma a_t^delta.
inline double reliability(double a_n, double a_p, double a_r, double a_t, const ReliabilityParams& p) {
  return powe(a_n, p.alpha) * powe(a_p, p.beta) * powe(a_r, p.gamma) * powe(a_t, p.delta);
}

// Range compliance tolerance: tau = k_tau sqrt(sf^2 + sg^2) + c_tau t_front / (f_eye max(|n.v|, cos 80)).
inline double range_tolerance(double sigma_front, double sigma_frag, double t_front, double f_eye,
                              double n_dot_v, const ReliabilityParams& p) {
  const double footprint = t_front / (f_eye * std::max(std::abs(n_dot_v), std::cos(80 * kDeg)));
  return p.k_tau * std::sqrt(sigma_front * sigma_front + sigma_frag * sigma_frag) + p.c_tau * footprint;
}

}  // namespace texel
