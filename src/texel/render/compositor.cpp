#include "texel/render/compositor.h"

#include <algorithm>

#include "texel/core/error.h"
#include "texel/render/fragment_lists.h"
#include "texel/render/view_math.h"

namespace texel::render {

namespace {

class PassesCompositor final : public CompositorPass {
 public:
  void accumulate(const Frame& f) override {
    int most = 0;
    for (const GroupDraw& d : f.draws) most = std::max(most, d.count);
    f.targets.ensure_layers(most, f.layers_fit);  // once, for the largest group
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

void draw_layers(const Frame& f, const GroupDraw& d, int first, int n, int layer_base) {
  if (n <= 0 || d.commands == 0) return;
  FrameTargets& t = f.targets;
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, t.layer_fbo.id());
  glDisable(GL_BLEND);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_GREATER);
  glDepthMask(GL_TRUE);
  f.scans.bind(*d.group);
  const gpu::Program& ones = scan_program(f.shaders, "PASS_LAYER", {"A_T_ONE 1"});  // frame.h says why
  const gpu::Program& rest = scan_program(f.shaders, "PASS_LAYER");
  const GLuint none[4] = {0, 0, 0, 0};  // t = 0: no fragment
  const float depth_far = 0;
  for (int k = 0; k < n; ++k) {
    glNamedFramebufferTextureLayer(t.layer_fbo.id(), GL_COLOR_ATTACHMENT0, t.layers.id(), 0, layer_base + k);
    glNamedFramebufferTextureLayer(t.layer_fbo.id(), GL_DEPTH_ATTACHMENT, t.layers_depth.id(), 0, layer_base + k);
    // A framebuffer clear, not glClearTexSubImage: llvmpipe clears a bound target tile by tile
    // as it draws (the texture clear cost ~10 % of a room frame).
    glClearNamedFramebufferuiv(t.layer_fbo.id(), GL_COLOR, 0, none);
    glClearNamedFramebufferfv(t.layer_fbo.id(), GL_DEPTH, 0, &depth_far);
    const ScanCommands& sc = d.scan_commands[static_cast<size_t>(first + k)];
    ones.use();
    draw_commands(f, d, sc.first[0], sc.count[0]);
    rest.use();
    draw_commands(f, d, sc.first[1], sc.count[1]);
  }
}

namespace {

// The supersampled target's size, for passes that turn gl_FragCoord into an eye ray (view_ray.glsl).
Eigen::Vector2f target_size(const Frame& f) {
  return {float(f.targets.w * f.targets.ss), float(f.targets.h * f.targets.ss)};
}

// A full-screen pass over the layers of every drawn scan (layer k = draw-list entry k).
void layer_pass(const Frame& f, const gpu::Program& p, int drawn) {
  const GLuint layers[2] = {f.targets.layers.id(), f.targets.layers_depth.id()};
  glBindTextures(10, 2, layers);
  p.use();
  p.set("u_layer_count", drawn);
  p.set("u_target_size", target_size(f));
  glBindVertexArray(f.vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
}

}  // namespace

void front_from_layers(const Frame& f, int drawn) {
  layer_pass(f, f.shaders.get({"fullscreen.vert.glsl", "layers_front.frag.glsl"}), drawn);
}

void composite_from_layers(const Frame& f, const GroupDraw& d) {
  f.scans.bind(*d.group);
  layer_pass(f, f.shaders.get({"fullscreen.vert.glsl", "layers_composite.frag.glsl"},
                              {f.opts.mode == Mode::Best ? "BEST" : "BLEND"}), d.count);
}

namespace {

// The scans [first, first + n) of group d, in layers layer_base.., ranked against the front into
// the accumulation target (bound with accumulation_state's state here).
void composite_layers(const Frame& f, const GroupDraw& d, int first, int n, int layer_base) {
  const gpu::Program& composite =
      f.shaders.get({"fullscreen.vert.glsl", "layers.frag.glsl"}, {f.opts.mode == Mode::Best ? "BEST" : "BLEND"});
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, f.targets.accumulation.id());
  accumulation_state(f.opts.mode);
  f.scans.bind(*d.group);
  const GLuint layers[2] = {f.targets.layers.id(), f.targets.layers_depth.id()};
  glBindTextures(10, 2, layers);
  composite.use();
  composite.set("u_list_offset", d.offset + first);
  composite.set("u_list_count", n);
  composite.set("u_layer_base", layer_base);
  composite.set("u_target_size", target_size(f));
  glBindVertexArray(f.vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
}

}  // namespace

void accumulate_by_geometry(const Frame& f, const GroupDraw& d) {
  if (d.count == 0 || d.commands == 0) return;
  if (f.layers_drawn) {  // the frame drew every scan into its layer (renderer.cpp: one geometry pass)
    composite_layers(f, d, 0, d.count, d.offset);
    return;
  }
  const int batch = f.targets.ensure_layers(d.count, f.layers_fit);
  for (int b = 0; b < d.count; b += batch) {
    const int n = std::min(batch, d.count - b);
    draw_layers(f, d, b, n, 0);
    composite_layers(f, d, b, n, 0);
  }
}

Compositor choose_compositor(size_t triangles, size_t covered_samples, int scans_drawn, double walk_cells) {
  // Fitted on llvmpipe, 2 cores, to 15 bench configurations x best / blend beyond the layer budget
  // (docs/PERFORMANCE.md "The cost model after the silhouettes"; scripts/bench-projective-walk.sh):
  // passes' second geometry pass costs ~kTriangle ms per million triangles; projective's walks
  // ~kSearch ms per million covered supersamples x drawn scans plus ~kCell per million supersamples
  // x further cells walked (walk_cells: the drawn scans' estimate, ScanChoice::walk_cells, summed),
  // plus ~kFixed ms for its full-screen passes. The same for best and blend at every sample count.
  constexpr double kTriangle = 150.0, kFixed = 10.0, kSearch = 440.0, kCell = 190.0;
  const double c = 1e-6 * static_cast<double>(covered_samples);
  const double n = std::max(0, scans_drawn);
  const double further = std::max(0.0, walk_cells - n);
  const double passes_extra = kTriangle * 1e-6 * static_cast<double>(triangles);
  const double projective_extra = kSearch * c * n + kCell * c * further + kFixed;
  return projective_extra < passes_extra ? Compositor::Projective : Compositor::Passes;
}

Compositor choose_compositor(const FrameStats& frame) {
  // passes in one geometry pass (every drawn scan in its layer) was the faster in every frame
  // measured (docs/PERFORMANCE.md "One geometry pass"); the model decides only beyond the layers.
  if (frame.layers_fit) return Compositor::Passes;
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
