#pragma once
// Projection of a view for the GPU and small colour helpers.
#include <Eigen/Core>
#include <limits>

#include "texel/core/camera.h"
#include "texel/core/image.h"

namespace texel::render {

// clip_from_camera of pinhole intrinsics (OpenGL camera axes; image row 0 at the top of NDC),
// reverse z for glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE): depth = near (far - t) / (t (far -
// near)) for z-depth t, 1 at the near plane and 0 at the far one (an infinite far plane gives near /
// t), so pixel (u, v) centres land on (u + 0.5, v + 0.5) of DESIGN.md §3. The renderer's planes:
// scan_select.h depth_range (they hug the model, so depth keeps t - near to ~1e-7 of the model's
// depth however far the eye is).
constexpr double kNearPlane = 1e-3;  // metres
Mat4d clip_from_camera(const Intrinsics& k, double near = kNearPlane,
                       double far = std::numeric_limits<double>::infinity());

// sRGB (0..1) to linear light, per component.
Eigen::Vector3f srgb_to_linear(const Eigen::Vector3f& c);

// A straight-alpha RGBA render composited over `background` (sRGB 0..1) in linear light, as the
// viewer's window shows it: RGB, for image files without alpha (JPEG, BMP), whose partly covered
// edge pixels would otherwise keep their foreground colour unblended.
ImageU8 over_background(const ImageU8& rgba, const Eigen::Vector3f& background);

}  // namespace texel::render
