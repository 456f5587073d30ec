#include "texel/gpu/window.h"

#include <epoxy/gl.h>
#include <GLFW/glfw3.h>

#include "texel/core/error.h"

namespace texel::gpu {

namespace {
std::string g_glfw_error;
void on_glfw_error(int, const char* msg) { g_glfw_error = msg ? msg : "unknown"; }
}  // namespace

WindowContext::WindowContext(int width, int height, const std::string& title) {
  glfwSetErrorCallback(on_glfw_error);
  if (!glfwInit()) throw Error("cannot open a window: " + g_glfw_error + " (is DISPLAY set? use xvfb-run for headless)");
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
#ifndef NDEBUG
  glfwWindowHint(GLFW_OPENGL_DEBUG_CONTEXT, GLFW_TRUE);
#endif
  window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (!window_) {
    glfwTerminate();
    throw Error("cannot create an OpenGL 4.5 core window: " + g_glfw_error);
  }
  make_current();
  glfwSwapInterval(0);
  info_.egl_device = "GLFW window";
  init_gl_state(info_);
}

WindowContext::~WindowContext() {
  if (window_) glfwDestroyWindow(window_);
  glfwTerminate();
}

void WindowContext::make_current() { glfwMakeContextCurrent(window_); }

void WindowContext::framebuffer_size(int& w, int& h) const { glfwGetFramebufferSize(window_, &w, &h); }

}  // namespace texel::gpu
