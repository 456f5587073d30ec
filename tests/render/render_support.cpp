#include "render/render_support.h"

namespace texel::test {

gpu::Context& gl() {
  static std::unique_ptr<gpu::Context> ctx = [] {
    gpu::tune_allocator_for_rendering();
    return gpu::create_headless_context();
  }();
  ctx->make_current();
  return *ctx;
}

bool near_color(const ImageU8& img, int x, int y, const Eigen::Vector3i& c, int tol) {
  for (int ch = 0; ch < 3; ++ch)
    if (std::abs(int(img.at(x, y, ch)) - c[ch]) > tol) return false;
  return true;
}

render::RenderResult render_with(const TexelModel& m, const CameraView& v, render::Mode mode, render::Compositor c,
                                 int samples, std::vector<int> exclude) {
  render::Renderer r(gl(), m);
  render::RenderOptions o;
  o.mode = mode;
  o.compositor = c;
  o.samples = samples;
  o.exclude_scans = std::move(exclude);
  return r.render(v, o);
}

}  // namespace texel::test
