#include "texel/render/compositor.h"

#include <algorithm>

#include "texel/core/error.h"
#include "texel/render/fragment_lists.h"

namespace texel::render {

namespace {

class PassesCompositor final : public CompositorPass {
 public:
  void accumulate(const Frame& f) override {
    for (const GroupDraw& d : f.draws) accumulate_by_geometry(f, d);
  }
};

class ProjectiveCompositor final : public CompositorPass {
 public:
  void accumulate(const Frame& f) override {
    const gpu::Program& p = f.shaders.get({"fullscreen.vert.glsl", "projective.frag.glsl"},
                                          {f.opts.mode == Mode::Best ? "BEST" : "BLEND"});
    for (const GroupDraw& d : f.draws) {
      if (d.count == 0) continue;
      if (d.group->model == DepthModel::Xyz) {
        accumulate_by_geometry(f, d);
        continue;
      }
      f.scans.bind(*d.group);
      glBindVertexArray(f.vao);
      p.use();
      p.set("u_list_offset", d.offset);
      p.set("u_list_count", d.count);
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }
  }
};

}  // namespace

void accumulation_state(Mode mode) {
  if (mode == Mode::Best) {
    glDisable(GL_BLEND);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    glDepthMask(GL_TRUE);
  } else {
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_ADD);
    glBlendFunc(GL_ONE, GL_ONE);
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
  }
}

void accumulate_by_geometry(const Frame& f, const GroupDraw& d) {
  const bool best = f.opts.mode == Mode::Best;
  draw_group(f, scan_program(f.shaders, best ? "PASS_ACCUM_BEST" : "PASS_ACCUM_BLEND"), d);
}

Compositor choose_compositor(size_t triangles, size_t covered_samples, int scans_drawn, double walk_cells) {
  // Fitted on llvmpipe, 2 cores, to 15 bench configurations x best / blend (docs/PERFORMANCE.md
  // "The exact projective compositor"): passes' second geometry pass costs ~kTriangle ms per million
  // triangles; projective's walks ~kSearch ms per million covered supersamples x drawn scans plus
  // ~kCell per million supersamples x further cells walked (walk_cells: the drawn scans' estimate,
  // ScanChoice::walk_cells, summed), plus ~kFixed ms for its full-screen passes. The same for best
  // and blend at every sample count since blend's pixel-rate pass went (session 13).
  constexpr double kTriangle = 290.0, kFixed = 10.0, kSearch = 210.0, kCell = 150.0;
  const double c = 1e-6 * static_cast<double>(covered_samples);
  const double n = std::max(0, scans_drawn);
  const double further = std::max(0.0, walk_cells - n);
  const double passes_extra = kTriangle * 1e-6 * static_cast<double>(triangles);
  const double projective_extra = kSearch * c * n + kCell * c * further + kFixed;
  return projective_extra < passes_extra ? Compositor::Projective : Compositor::Passes;
}

Compositor choose_compositor(const FrameStats& frame) {
  return choose_compositor(frame.triangles, frame.covered_samples, frame.scans_drawn, frame.walk_cells);
}

std::unique_ptr<CompositorPass> make_compositor(Compositor c) {
  switch (c) {
    case Compositor::Auto: break;  // resolved per frame by the renderer
    case Compositor::Passes: return std::make_unique<PassesCompositor>();
    case Compositor::Projective: return std::make_unique<ProjectiveCompositor>();
    case Compositor::Lists: return make_lists_compositor();
  }
  throw InternalError("unknown compositor");
}

}  // namespace texel::render
