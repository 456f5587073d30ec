// Used by tests/render/reliability_gltest: evaluates every reliability.glsl function on the
// inputs in `In` (8 floats per case) so the test can compare them with the C++ reference.
layout(local_size_x = 64) in;
#include "reliability.glsl"

layout(std430, binding = 0) readonly buffer In { float u_in[]; };
layout(std430, binding = 1) writeonly buffer Out { float u_out[]; };
uniform int u_count;
uniform float u_exp[4];  // alpha beta gamma delta
uniform vec2 u_tau;      // k_tau c_tau

void main() {
  int i = int(gl_GlobalInvocationID.x);
  if (i >= u_count) return;
  float x[8];
  for (int k = 0; k < 8; ++k) x[k] = u_in[8 * i + k];
  ReliabilityParams p = ReliabilityParams(u_exp[0], u_exp[1], u_exp[2], u_exp[3], u_tau.x, u_tau.y);
  int o = 8 * i;
  u_out[o + 0] = normal_accuracy(x[0]);
  u_out[o + 1] = pov_confidence(x[1]);
  u_out[o + 2] = range_confidence(x[2], x[3]);
  u_out[o + 3] = triangle_rho(x[4], x[5], x[6], x[7]);
  u_out[o + 4] = triangle_reliability(x[4] * 10.0 - 1.0);
  u_out[o + 5] = reliability(x[0], x[1], clamp(x[2], 0.0, 1.0), clamp(x[3], 0.0, 1.0), p);
  u_out[o + 6] = range_tolerance(x[3], x[7], x[5], x[2] * 1000.0, x[1], p);
  u_out[o + 7] = range_sigma(x[7], x[3], x[5], x[6]);
}
