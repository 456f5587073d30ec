#pragma once
// Shared by the renderer's GL tests: one headless context per test binary, pixel classification.
#include <gtest/gtest.h>

#include "render/scenes.h"
#include "support/test_support.h"
#include "texel/gpu/context.h"
#include "texel/render/renderer.h"

namespace texel::test {

gpu::Context& gl();

// How a rendered pixel's colour compares with an expected one (sRGB bytes).
bool near_color(const ImageU8& img, int x, int y, const Eigen::Vector3i& c, int tol = 3);

render::RenderResult render_with(const TexelModel& m, const CameraView& v, render::Mode mode,
                                 render::Compositor c = render::Compositor::Projective, int samples = 1,
                                 std::vector<int> exclude = {});

}  // namespace texel::test
