// The headless GL layer: a 4.5 core context, embedded shaders, readable compile errors.
#include <gtest/gtest.h>

#include "texel/core/error.h"
#include "texel/gpu/context.h"
#include "texel/gpu/shader.h"

using namespace texel;

TEST(GpuContext, HeadlessGl45Core) {
  auto ctx = gpu::create_headless_context();
  ASSERT_TRUE(ctx);
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  EXPECT_GE(major * 10 + minor, 45);
  EXPECT_FALSE(ctx->info().renderer.empty());
  std::printf("GL renderer: %s (%s)\n", ctx->info().renderer.c_str(), ctx->info().egl_device.c_str());
}

TEST(GpuContext, EmbeddedShadersPresent) {
  EXPECT_TRUE(gpu::embedded_shaders().count("common.glsl"));
  EXPECT_NE(gpu::shader_source("common.glsl").find("srgb_to_linear"), std::string::npos);
}

TEST(GpuContext, ComputeShaderRunsAndIncludeWorks) {
  auto ctx = gpu::create_headless_context();
  gpu::Program p({"test_fill.comp.glsl"});
  gpu::Buffer buf = gpu::make_buffer();
  glNamedBufferStorage(buf.id(), 16 * sizeof(float), nullptr, GL_DYNAMIC_STORAGE_BIT | GL_MAP_READ_BIT);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, buf.id());
  p.use();
  glDispatchCompute(1, 1, 1);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  float out[16];
  glGetNamedBufferSubData(buf.id(), 0, sizeof out, out);
  // srgb_to_linear(1.0) = 1 and (0.5) = 0.214
  EXPECT_NEAR(out[0], 1.0f, 1e-5);
  EXPECT_NEAR(out[1], 0.21404f, 1e-4);
}

TEST(GpuContext, CompileErrorNamesFileAndLine) {
  auto ctx = gpu::create_headless_context();
  try {
    gpu::Program p({"test_broken.frag.glsl"});
    FAIL() << "broken shader compiled";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("test_broken.frag.glsl:4"), std::string::npos) << msg;
    EXPECT_NE(msg.find("   4 | "), std::string::npos) << msg;  // numbered source
  }
}
