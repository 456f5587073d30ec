// The accumulation target of the compositors' full-screen passes (projective, lists) and how a
// pixel's competing fragments are written to it: best keeps the largest w (the depth test on w,
// GL_GREATER, keeps the best across scan groups) and the winner's z-depth, blend adds (sum w c,
// sum w) and sum w t. The resolve turns the second into the depth of the surface shown (DESIGN.md §4
// "Depth"), not the front's, which is the nearest of several noisy scans.
layout(location = 0) out vec4 f_accum;
layout(location = 1) out float f_accum_t;

void write_accumulation(vec3 best_c, float best_w, float best_t, vec3 sum_c, float sum_w, float sum_wt) {
#ifdef BEST
  if (!(best_w > 0.0)) discard;
  f_accum = vec4(best_c, best_w);
  f_accum_t = best_t;
  gl_FragDepth = best_w;
#else
  if (!(sum_w > 0.0)) discard;
  f_accum = vec4(sum_c, sum_w);
  f_accum_t = sum_wt;
#endif
}
