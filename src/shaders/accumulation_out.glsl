// The accumulation target of the compositors' full-screen passes (projective, lists) and how a
// pixel's competing fragments are written to it: best keeps the largest w (the depth test on w,
// GL_GREATER, keeps the best across scan groups), blend adds (sum w c, sum w).
layout(location = 0) out vec4 f_accum;

void write_accumulation(vec3 best_c, float best_w, vec3 sum_c, float sum_w) {
#ifdef BEST
  if (!(best_w > 0.0)) discard;
  f_accum = vec4(best_c, best_w);
  gl_FragDepth = best_w;
#else
  if (!(sum_w > 0.0)) discard;
  f_accum = vec4(sum_c, sum_w);
#endif
}
