// The ranking of a pixel's layers (layer_targets.glsl) against its front with the weights every
// compositor uses (composite.glsl): the most reliable complying fragment (BEST) or the weighted sum
// of their colours (BLEND). Needs scan_textures.glsl, composite.glsl, layer_targets.glsl and the
// a_t buffer (u_triangle_a_t, scan.frag.glsl).
struct LayerRank {
  float best_w;
  int best_id;
  vec3 best_q;  // the winner's point
  uint best_code;  // and its reach code (reach_code_point gives its colour point)
  float best_t;
  float sum_w;
  vec3 sum_c;
  float sum_wt;  // sum w t: blend's depth (DESIGN.md §4 "Depth")
};

// Ranks the layers [layer_base, layer_base + count), draw-list entries list_offset.., at px, whose
// eye ray is `ray`.
LayerRank rank_layers(ivec2 px, Front front, ViewRay ray, int list_offset, int layer_base, int count) {
  LayerRank r = LayerRank(0.0, -1, vec3(0.0), 0u, 0.0, 0.0, vec3(0.0), 0.0);
  // composite.glsl's competing_weight in the form that reuses what a layer has: every point on the
  // eye ray sees the eye along -dir, and each layer's range and sigma serve both its compliance and
  // its terms (llvmpipe runs a layer's body for a whole block of supersamples if one needs it).
  vec3 v = -ray.dir;
  // Two loops per 32 layers: the first finds the layers that comply with the front (a bit each),
  // the second ranks only those. llvmpipe runs a loop's body while any supersample of a block
  // needs it, so the heavy part runs as often as the most layers that comply, not once per layer.
  for (int base = 0; base < count; base += 32) {
    int n = min(count - base, 32);
    uint complying = 0u;
    for (int k = 0; k < n; ++k) {
      float depth = texelFetch(u_layer_depth, ivec3(px, layer_base + base + k), 0).r;
      if (!(depth > 0.0)) continue;
      float s = depth_past_near(depth);
      int id = u_draw_list[list_offset + base + k];
      vec3 q = ray_point(ray, s);
      float sigma = scan_sigma(id, length(u_scans[id].origin.xyz - q));  // as the second loop
      if (range_compliant_sigma(front, sigma, s)) complying |= 1u << uint(k);
    }
    while (complying != 0u) {
      int k = findLSB(complying);
      complying &= complying - 1u;
      int layer = layer_base + base + k;
      float s = depth_past_near(texelFetch(u_layer_depth, ivec3(px, layer), 0).r);
      float t = depth_near() + s;
      int id = u_draw_list[list_offset + base + k];
      vec3 q = ray_point(ray, s);
      vec3 to_scan = u_scans[id].origin.xyz - q;
      float range = length(to_scan);
      float sigma = scan_sigma(id, range);
      uvec2 d = texelFetch(u_layers, ivec3(px, layer), 0).xy;
      vec4 terms = fragment_terms_at(oct_decode(unpackSnorm2x16(d.x)), v, to_scan, range, sigma);
      if (terms.w <= 0.0) continue;  // back-facing (the layer draw discarded these by its own v)
      // The layer pass found whether q lies in a reach (scan.frag.glsl PASS_LAYER, reach_code): on
      // llvmpipe a branch costs whether it is taken or not, and the reach test here, with its texel
      // fetches, cost a fifth of a best frame.
      float a_t = 1.0;
      uint code = 0u;
      if (d.y != kAtOne) {
        code = d.y >> kReachShift;
        a_t = abs(texelFetch(u_triangle_a_t, int(d.y & kAtIndexMask)).r) * (code != 0u ? kReachTrust : 1.0);
      }
      float w = reliability(terms.x, terms.y, terms.z, a_t, frame_params());
      if (!(w > 0.0)) continue;
#ifdef BLEND
      r.sum_w += w;
      r.sum_wt += w * t;
      r.sum_c += w * scan_color_at(id, reach_code_point(id, q, code), t, false);
#else
      if (w > r.best_w) {  // ties keep the earlier scan, as the depth test on w across batches
        r.best_w = w;
        r.best_id = id;
        r.best_q = q;
        r.best_code = code;
        r.best_t = t;
      }
#endif
    }
  }
  return r;
}

// The winner's colour (BEST), looked up at its colour point (scan_textures.glsl color_point).
vec3 best_color(LayerRank r) {
  return scan_color_at(r.best_id, reach_code_point(r.best_id, r.best_q, r.best_code), r.best_t, false);
}
