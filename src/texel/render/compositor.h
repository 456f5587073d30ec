#pragma once
// Compositors (DESIGN.md §5): ways to find, for each pixel, the fragments of every scan that lie
// on the front surface and rank them. Each one fills the accumulation target from the front
// surface of the geometry pass; the resolve then turns it into best / blend colour and depth. The `lists`
// compositor (issue 7) is another implementation of this interface.
#include <memory>

#include "texel/render/frame.h"

namespace texel::render {

class CompositorPass {
 public:
  virtual ~CompositorPass() = default;
  // Accumulates the competing fragments for opts.mode (Best or Blend) into f.targets.accumulation,
  // which the caller has cleared and bound with the state that mode needs (see accumulation_state).
  virtual void accumulate(const Frame& f) = 0;
};

// Blend adds (w c, w) and w t; best keeps the largest w, and its t, with a depth test on w.
void accumulation_state(Mode mode);

// passes: a second pass over the geometry, into per-scan layers. projective: one full-screen pass per scan group
// (xyz groups, which have no grid to project into, take the passes path).
std::unique_ptr<CompositorPass> make_compositor(Compositor c);

// The compositor `auto` runs: projective when its full-screen pass (a walk per covered supersample
// and drawn scan over the grid cells its compliance window spans, walk_cells in all) is expected
// to cost less than the passes compositor's second geometry pass (per triangle). The same for
// best and blend at any sample count. Constants fitted on llvmpipe (docs/PERFORMANCE.md "The exact
// projective compositor").
Compositor choose_compositor(size_t triangles, size_t covered_samples, int scans_drawn, double walk_cells);
// The same for a frame the renderer drew (frame.triangles of frame.scans_drawn scans, its
// covered supersamples): the renderer's choice, and bench's report of it. passes whenever every
// drawn scan fits a layer (its one geometry pass); the model above beyond.
Compositor choose_compositor(const FrameStats& frame);

// The passes path for one group, shared by both compositors: its scans drawn again, each into its
// own layer (its nearest front-facing fragment per supersample), a batch of layers at a time, then
// a full-screen pass ranks each batch's layers against the front (layers.frag.glsl).
void accumulate_by_geometry(const Frame& f, const GroupDraw& d);

// The per-scan layers (FrameTargets::ensure_layers): group d's drawn scans [first, first + n),
// scan first + k cleared and drawn into layer layer_base + k (its nearest front-facing fragment
// per supersample: back faces discarded, the layer's own depth test).
void draw_layers(const Frame& f, const GroupDraw& d, int first, int n, int layer_base);

// After every drawn scan went into its layer (Frame::layers_drawn), into the bound framebuffer:
// the front surface, g0 and g1, as the front pass would write it (layers_front.frag.glsl)...
void front_from_layers(const Frame& f, int drawn);
// ...or, when those scans are all of group d, the whole of best / blend per supersample: g0 and
// the final colour in g2 (layers_composite.frag.glsl), so the colour pass, the compositor's
// ranking pass and the accumulation target are not needed.
void composite_from_layers(const Frame& f, const GroupDraw& d);

}  // namespace texel::render
