#pragma once
// A GLFW window with an OpenGL 4.5 core context: the viewer's counterpart of the headless context.
#include <string>

#include "texel/gpu/context.h"

struct GLFWwindow;

namespace texel::gpu {

class WindowContext final : public Context {
 public:
  // Throws texel::Error when no window can be opened (no display, no GL 4.5).
  WindowContext(int width, int height, const std::string& title);
  ~WindowContext() override;
  WindowContext(const WindowContext&) = delete;
  WindowContext& operator=(const WindowContext&) = delete;
  void make_current() override;
  GLFWwindow* window() const { return window_; }
  void framebuffer_size(int& w, int& h) const;

 private:
  GLFWwindow* window_ = nullptr;
};

}  // namespace texel::gpu
