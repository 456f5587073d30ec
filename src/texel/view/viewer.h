#pragma once
// `texel view`: an interactive GLFW window with the same renderer as `texel render`, a Dear ImGui
// panel, orbit/pan/zoom/fly camera, jumps to scan and test views, screenshots and scripts.
#include <filesystem>
#include <string>

#include "texel/render/renderer.h"
#include "texel/view/moving_budget.h"

namespace texel::view {

struct ViewerOptions {
  int width = 1280, height = 720;          // window size
  render::RenderOptions render;            // blend, black background by default (as texel render)
  std::string initial_view;                // "scan:K", "test:K" or "" (frame all)
  bool hide_ui = false;                    // hide the panel
  std::filesystem::path screenshot;        // saved at the run's last frame (frames, or the script's quit)
  int frames = 0;                          // 0 = run until closed
  std::filesystem::path script;            // timed actions (view_script.h)
  double moving_scale = 0.5;               // resolution scale while the camera moves (the largest, when
                                           // adapting to moving_target_ms)
  double moving_target_ms = 66;            // while moving, adapt towards this whole-frame time: the
                                           // scale down to kMinMovingScale, then fewer scans
                                           // (moving_budget.h; 0 = fixed scale, all scans)
  std::filesystem::path stats;             // optional JSON of frame times, written on exit (not when
                                           // interrupted): "frames" rendered, one per array entry
};

// Runs the viewer until the window is closed, the frame count is reached or the script quits.
// Returns the process exit code.
int run_viewer(const TexelModel& model, const ViewerOptions& opts);

}  // namespace texel::view
