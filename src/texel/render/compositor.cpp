#include "texel/render/compositor.h"

#include <algorithm>
#include <cmath>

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
  // blend with supersampling: each group first runs at the output size over the pixels whose
  // supersamples share one surface (projective.frag.glsl PIXEL_PASS), then per supersample over the
  // rest: most pixels are searched once, not S x S times (docs/PERFORMANCE.md "Pixel-rate compositing").
  void accumulate(const Frame& f) override {
    const bool best = f.opts.mode == Mode::Best;
    const std::string mode = best ? "BEST" : "BLEND";
    const FrameTargets& t = f.targets;
    // best stays per supersample: where two scans' w are close its winner changes from sample to
    // sample (each one's normal), and one pixel-wide winner then differs by a whole texture.
    const bool pixel_rate = t.ss > 1 && !best;
    const std::vector<std::string> files{"fullscreen.vert.glsl", "projective.frag.glsl"};
    const gpu::Program& p = f.shaders.get(files, pixel_rate ? std::vector<std::string>{mode, "USE_PIXEL_RESULT"}
                                                            : std::vector<std::string>{mode});
    for (const GroupDraw& d : f.draws) {
      if (d.count == 0) continue;
      if (d.group->model == DepthModel::Xyz) {
        accumulate_by_geometry(f, d);
        continue;
      }
      f.scans.bind(*d.group);
      glBindVertexArray(f.vao);
      if (pixel_rate) {
        const gpu::Program& pp = f.shaders.get(files, {mode, "PIXEL_PASS"});
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, t.pixel.id());
        glViewport(0, 0, t.w, t.h);
        glDisable(GL_BLEND);
        glDisable(GL_DEPTH_TEST);
        pp.use();
        pp.set("u_list_offset", d.offset);
        pp.set("u_list_count", d.count);
        pp.set("u_ss", t.ss);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, t.accumulation.id());
        glViewport(0, 0, t.w * t.ss, t.h * t.ss);
        accumulation_state(f.opts.mode);
        glBindTextureUnit(10, t.pixel_accum.id());
      }
      p.use();
      p.set("u_list_offset", d.offset);
      p.set("u_list_count", d.count);
      if (pixel_rate) p.set("u_ss", t.ss);
      glDrawArrays(GL_TRIANGLES, 0, 3);
      if (pixel_rate) glBindTextureUnit(10, 0);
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

Compositor choose_compositor(Mode mode, size_t triangles, size_t covered_samples, int ss, int scans_drawn,
                             double walk_cells) {
  // Fitted on llvmpipe, 2 cores, to 15 bench configurations x best / blend (docs/PERFORMANCE.md
  // "The exact projective compositor"): passes' second geometry pass costs ~kTriangle ms per million
  // triangles; projective's walks ~kSearch ms per million covered supersamples x drawn scans plus
  // ~kCell per million supersamples x further cells walked (walk_cells: the drawn scans' estimate,
  // ScanChoice::walk_cells, summed), less for blend with supersampling (most pixels searched once,
  // the colour per sample), plus ~kFixed ms for its full-screen passes.
  constexpr double kTriangle = 290.0, kFixed = 10.0;
  const bool pixel_rate = mode == Mode::Blend && ss > 1;
  const double k_search = pixel_rate ? 25.0 : 210.0, k_cell = pixel_rate ? 120.0 : 150.0;
  const double c = 1e-6 * static_cast<double>(covered_samples);
  const double n = std::max(0, scans_drawn);
  const double further = std::max(0.0, walk_cells - n);
  const double passes_extra = kTriangle * 1e-6 * static_cast<double>(triangles);
  const double projective_extra = k_search * c * n + k_cell * c * further + kFixed;
  return projective_extra < passes_extra ? Compositor::Projective : Compositor::Passes;
}

Compositor choose_compositor(const FrameStats& frame, Mode mode, int samples) {
  const int ss = static_cast<int>(std::lround(std::sqrt(samples)));
  return choose_compositor(mode, frame.triangles, frame.covered_samples, ss, frame.scans_drawn, frame.walk_cells);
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
