// The last pass: S x S supersamples per output pixel averaged in linear light over the covered
// ones (alpha = coverage, straight), sRGB encoded; z-depth averaged over the covered samples.
// Defines: COMPOSITE (best / blend: colour and depth from the accumulation target) and BLEND; XRAY (the
// accumulation holds premultiplied colour and opacity, which is the coverage); LABELS (scan-id:
// the majority colour, not the mean).
#include "common.glsl"

layout(binding = 4) uniform sampler2D u_g0;     // front point, z-depth (0 = uncovered; after the one composite
                                                // pass, the shown surface's z-depth)
layout(binding = 6) uniform sampler2D u_g2;     // direct colour / the front fragment's colour
layout(binding = 7) uniform sampler2D u_accum;  // best: (colour, w); blend: (sum w c, sum w)
layout(binding = 3) uniform sampler2D u_accum_t;  // best: the winner's z-depth; blend: sum w t

uniform int u_ss;          // samples per axis
uniform vec3 u_background; // linear rgb
uniform int u_opaque;      // 1: composite over the background (a window), 0: straight alpha

layout(location = 0) out vec4 f_color;
layout(location = 1) out float f_depth;

void main() {
  ivec2 base = ivec2(gl_FragCoord.xy) * u_ss;
  vec3 sum = vec3(0.0);
  float depth = 0.0;
  int covered = 0;
#ifdef XRAY
  float opacity = 0.0;
  for (int y = 0; y < u_ss; ++y)
    for (int x = 0; x < u_ss; ++x) {
      ivec2 p = base + ivec2(x, y);
      vec4 a = texelFetch(u_accum, p, 0);
      sum += a.rgb;
      opacity += a.a;
      float t = texelFetch(u_g0, p, 0).w;
      if (t > 0.0) {
        depth += t;
        ++covered;
      }
    }
  float alpha = opacity / float(u_ss * u_ss);
  vec3 c = opacity > 0.0 ? sum / opacity : u_background;
  f_depth = covered > 0 ? depth / float(covered) : 0.0;
#elif defined(LABELS)
  // scan-id: colours are labels, so the pixel shows the one most of its covered supersamples show
  // (the first of them on a tie), never an average that is no scan's label.
  vec3 label = u_background;
  int votes = 0;
  for (int i = 0; i < u_ss * u_ss; ++i) {
    ivec2 p = base + ivec2(i % u_ss, i / u_ss);
    float t = texelFetch(u_g0, p, 0).w;
    if (!(t > 0.0)) continue;
    depth += t;
    ++covered;
    vec3 ci = texelFetch(u_g2, p, 0).rgb;
    int n = 0;
    for (int k = 0; k < u_ss * u_ss; ++k) {
      ivec2 q = base + ivec2(k % u_ss, k / u_ss);
      if (texelFetch(u_g0, q, 0).w > 0.0 && texelFetch(u_g2, q, 0).rgb == ci) ++n;
    }
    if (n > votes) {
      votes = n;
      label = ci;
    }
  }
  float alpha = float(covered) / float(u_ss * u_ss);
  vec3 c = label;
  f_depth = covered > 0 ? depth / float(covered) : 0.0;
  if (u_opaque == 1) {  // a label or the background, unmixed
    alpha = 2 * covered >= u_ss * u_ss ? 1.0 : 0.0;
    if (alpha == 0.0) f_depth = 0.0;
  }
#else
  for (int y = 0; y < u_ss; ++y)
    for (int x = 0; x < u_ss; ++x) {
      ivec2 p = base + ivec2(x, y);
      float t = texelFetch(u_g0, p, 0).w;
      if (!(t > 0.0)) continue;
      vec3 c = texelFetch(u_g2, p, 0).rgb;
#ifdef COMPOSITE
      vec4 a = texelFetch(u_accum, p, 0);
      // The depth of the surface shown (DESIGN.md §4 "Depth"), as layers_composite.frag.glsl.
#ifdef BLEND
      if (a.w >= 1e-6) {  // else: the front-most fragment's colour and depth (DESIGN.md §4)
        c = a.rgb / a.w;
        t = texelFetch(u_accum_t, p, 0).r / a.w;
      }
#else
      if (a.w > 0.0) {
        c = a.rgb;
        t = texelFetch(u_accum_t, p, 0).r;
      }
#endif
#endif
      sum += c;
      depth += t;
      ++covered;
    }
  float alpha = float(covered) / float(u_ss * u_ss);
  vec3 c = covered > 0 ? sum / float(covered) : u_background;
  f_depth = covered > 0 ? depth / float(covered) : 0.0;
#endif
  if (u_opaque == 1) {
    c = mix(u_background, c, alpha);
    alpha = 1.0;
  }
  f_color = vec4(linear_to_srgb(c), alpha);
}
