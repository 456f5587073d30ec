#pragma once
// The `lists` compositor (DESIGN.md §5, issue 7): every fragment of every drawn scan goes into a
// per-pixel list (a buffer of nodes read as an image buffer, an atomic counter, a head-pointer
// image); a full-screen pass
// sorts each list by depth and applies range compliance and best / blend, or xray. The node
// buffer is sized from the scene: when a frame needs more nodes than it holds, the buffer grows
// to what the counter reports and the frame is drawn again; beyond the budget
// (RenderOptions::list_budget_mib) or the GPU's buffer-texture limit the frame fails with an
// error. Lists are never silently truncated.
#include <memory>

#include "texel/render/compositor.h"

namespace texel::render {

// Bytes per fragment node (uvec4 + uvec2).
constexpr size_t kListNodeBytes = 24;
// Fragments a pixel's sort keeps (the nearest); pixels with more are counted in FrameStats.
constexpr int kListMax = 32;

std::unique_ptr<CompositorPass> make_lists_compositor();

}  // namespace texel::render
