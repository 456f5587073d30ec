// The GLSL reliability functions (src/shaders/reliability.glsl) against the C++ reference
// (texel/model/reliability.h) on random inputs, through a compute shader.
#include <random>

#include <gtest/gtest.h>

#include "texel/gpu/context.h"
#include "texel/gpu/shader.h"
#include "texel/model/reliability.h"

using namespace texel;

namespace {

struct Case {
  float x[8];
};

void check_params(const ReliabilityParams& p, int n, uint32_t seed) {
  std::mt19937 rng(seed);
  auto uni = [&](double a, double b) { return static_cast<float>(std::uniform_real_distribution<double>(a, b)(rng)); };
  std::vector<Case> cases(static_cast<size_t>(n));
  for (auto& c : cases) {
    c.x[0] = uni(-1.2, 1.2);   // n.s
    c.x[1] = uni(-1, 1);       // s.v
    c.x[2] = uni(1e-4, 0.05);  // sigma_ref
    c.x[3] = uni(1e-4, 0.1);   // sigma
    c.x[4] = uni(0, 1);        // longest edge (and rho = 10 x - 1)
    c.x[5] = uni(0.1, 50);     // rbar
    c.x[6] = uni(1e-4, 1e-2);  // theta
    c.x[7] = uni(1e-4, 0.1);   // sigma(rbar)
  }
  gpu::Program prog({"reliability_check.comp.glsl"});
  gpu::Buffer in = gpu::make_buffer(), out = gpu::make_buffer();
  glNamedBufferStorage(in.id(), static_cast<GLsizeiptr>(cases.size() * sizeof(Case)), cases.data(), 0);
  glNamedBufferStorage(out.id(), static_cast<GLsizeiptr>(cases.size() * sizeof(Case)), nullptr, GL_MAP_READ_BIT);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, in.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, out.id());
  const float e[4] = {static_cast<float>(p.alpha), static_cast<float>(p.beta), static_cast<float>(p.gamma),
                      static_cast<float>(p.delta)};
  glProgramUniform1fv(prog.id(), prog.location("u_exp"), 4, e);
  prog.set("u_tau", Eigen::Vector2f(static_cast<float>(p.k_tau), static_cast<float>(p.c_tau)));
  prog.set("u_count", n);
  prog.use();
  glDispatchCompute(static_cast<GLuint>((n + 63) / 64), 1, 1);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  std::vector<Case> got(cases.size());
  glGetNamedBufferSubData(out.id(), 0, static_cast<GLsizeiptr>(got.size() * sizeof(Case)), got.data());
  ASSERT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));

  const char* names[8] = {"normal_accuracy", "pov_confidence", "range_confidence", "triangle_rho",
                          "triangle_reliability", "reliability", "range_tolerance", "range_sigma"};
  double worst[8] = {0};
  int failures = 0;
  for (size_t i = 0; i < cases.size(); ++i) {
    const float* x = cases[i].x;
    RangeNoise noise{x[7], x[3]};
    const double ref[8] = {
        normal_accuracy(x[0]),
        pov_confidence(x[1]),
        range_confidence(x[2], x[3]),
        triangle_rho(x[4], x[5], x[6], x[7]),
        triangle_reliability(x[4] * 10.0 - 1.0),
        reliability(x[0], x[1], std::clamp<double>(x[2], 0, 1), std::clamp<double>(x[3], 0, 1), p),
        range_tolerance(x[3], x[7], x[5], x[2] * 1000.0, x[1], p),
        noise.total(x[5], x[6]),
    };
    for (int k = 0; k < 8; ++k) {
      // Terms in 0..1 to 1e-4 absolute; unbounded quantities (rho, tau, sigma) to 1e-4 relative.
      const double err = std::abs(got[i].x[k] - ref[k]) / std::max(1.0, std::abs(ref[k]));
      worst[k] = std::max(worst[k], err);
      if (err > 1e-4 && failures++ < 10)
        ADD_FAILURE() << names[k] << " case " << i << ": GLSL " << got[i].x[k] << " vs C++ " << ref[k];
    }
  }
  for (int k = 0; k < 8; ++k) std::printf("  %-22s max error %.2e\n", names[k], worst[k]);
}

}  // namespace

TEST(ReliabilityGlsl, MatchesCppDefaults) {
  auto ctx = gpu::create_headless_context();
  check_params(ReliabilityParams{}, 20000, 1);
}

TEST(ReliabilityGlsl, MatchesCppZeroAndOddExponents) {
  auto ctx = gpu::create_headless_context();
  check_params(ReliabilityParams{0, 0, 0, 0, 2, 1}, 10000, 2);
  check_params(ReliabilityParams{2, 0, 0.5, 3, 4, 0}, 10000, 3);
}
