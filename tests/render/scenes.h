#pragma once
// Small scenes for the renderer tests, ray-cast exactly: axis-aligned rectangles with a solid
// or checkered colour, seen by pinhole texel cameras whose colour image shares the depth grid.
#include <functional>
#include <vector>

#include "texel/core/image.h"
#include "texel/model/texel_image.h"
#include "texel/synth/poses.h"

namespace texel::test {

struct Rect {
  int axis = 2;            // the rectangle lies in the plane x[axis] = offset
  double offset = 0;
  Eigen::Vector2d lo{-1, -1}, hi{1, 1};  // extent in the other two axes (in increasing axis order)
  Eigen::Vector3i color{200, 40, 40};
  Eigen::Vector3i color2{200, 40, 40};   // checker colour (same = solid)
  double checker = 0.1;                  // checker cell size (metres)
};

struct Scene {
  std::vector<Rect> rects;
};

// A camera pose at `eye` looking at `target` (OpenGL axes; `up` roughly +y of the image).
using synth::look_at;

struct CameraSpec {
  int w = 64, h = 48;
  double f = 60;
  double noise = 0;       // Gaussian range noise (metres), seeded
  uint32_t seed = 1;
};

// A texel image of `scene` from `world_from_camera`; samples that hit nothing have no return.
// The colour of each rectangle can be overridden per scan (tint) to tell scans apart.
TexelImage scan_scene(const Scene& scene, const Mat4d& world_from_camera, const CameraSpec& spec,
                      const Eigen::Vector3i* tint = nullptr);

// A view with the spec's intrinsics.
CameraView make_view(const Mat4d& world_from_camera, int w, int h, double f);

TexelModel make_model(std::vector<TexelImage> scans);

// PSNR (dB) of two RGBA8 images over the RGB of pixels where mask (if given) is non-zero.
double psnr_rgb(const ImageU8& a, const ImageU8& b, const std::vector<uint8_t>* mask = nullptr);
int max_abs_diff(const ImageU8& a, const ImageU8& b);

}  // namespace texel::test
