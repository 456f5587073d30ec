// The headless GL layer: a 4.5 core context, embedded shaders, readable compile errors.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "texel/core/error.h"
#include "texel/gpu/context.h"
#include "texel/gpu/limits.h"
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

// Sweep 26: a TEXEL_EGL_DEVICE that names no device fell back on software rendering silently.
TEST(GpuContext, AnEglDeviceThatIsNotThereIsAnError) {
  struct Unset {
    ~Unset() { unsetenv("TEXEL_EGL_DEVICE"); }
  } unset;
  for (const char* v : {"99", "abc", "99999999999999999999999"}) {
    setenv("TEXEL_EGL_DEVICE", v, 1);
    std::string what;
    try {
      gpu::create_headless_context();
    } catch (const Error& e) {
      what = e.what();
    }
    EXPECT_EQ(what.rfind("TEXEL_EGL_DEVICE: ", 0), 0u) << v << ": " << what;
  }
}

// Contexts share their EGL display: destroying one (synth's, say) must not terminate the display
// under another, nor unbind the other where it is current.
TEST(GpuContext, SecondContextComesAndGoesWithoutBreakingTheFirst) {
  auto a = gpu::create_headless_context();
  ASSERT_TRUE(a);
  {
    auto b = gpu::create_headless_context();
    ASSERT_TRUE(b);
    a->make_current();  // b is destroyed while a is current
  }
  GLint major = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  EXPECT_GE(major, 4);  // still current
  {
    auto c = gpu::create_headless_context();  // current now: its destruction unbinds it
    ASSERT_TRUE(c);
  }
  EXPECT_NO_THROW(a->make_current());
  GLuint tex = 0;
  glCreateTextures(GL_TEXTURE_2D, 1, &tex);
  glTextureStorage2D(tex, 1, GL_RGBA8, 4, 4);
  EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
  glDeleteTextures(1, &tex);
}

// The proxy query answers before anything is allocated: beyond the size limit no driver creates a
// texture; llvmpipe also refuses one over 2 GiB (a 16384x16384 render target used to take about
// 30 s to fail, and a group of many large colour images would fail to upload).
TEST(GpuContext, TextureFitsAsksTheDriverWithoutAllocating) {
  auto ctx = gpu::create_headless_context();
  const int max_size = gpu::query_limits().max_texture_size;
  EXPECT_TRUE(gpu::texture_fits(GL_RGBA32F, 64, 64));
  EXPECT_TRUE(gpu::texture_fits(GL_DEPTH_COMPONENT32F, 64, 64));
  EXPECT_TRUE(gpu::texture_fits(GL_RGBA8, 64, 64));
  EXPECT_FALSE(gpu::texture_fits(GL_RGBA32F, max_size + 1, 1));
  if (ctx->info().renderer.find("llvmpipe") != std::string::npos) {
    EXPECT_FALSE(gpu::texture_fits(GL_RGBA32F, 16384, 16384));  // 4 GiB
    EXPECT_TRUE(gpu::texture_fits(GL_RGBA32F, 16384, 4096));    // 1 GiB
    // 1920x1080 colour arrays with their 11 mip levels: 100 layers are 1.03 GiB, 300 are 3.1 GiB.
    EXPECT_TRUE(gpu::texture_fits(GL_SRGB8_ALPHA8, 1920, 1080, 100, 11));
    EXPECT_FALSE(gpu::texture_fits(GL_SRGB8_ALPHA8, 1920, 1080, 300, 11));
  }
  // An error left by earlier GL work is reported, not swallowed by the query.
  glBindTexture(GL_TEXTURE_2D, 0xdeadbeef);  // not a texture name: GL_INVALID_OPERATION
  EXPECT_THROW(gpu::texture_fits(GL_RGBA8, 64, 64), Error);
  EXPECT_TRUE(gpu::texture_fits(GL_RGBA8, 64, 64));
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
