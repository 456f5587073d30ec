#pragma once
// Draws a synth::Scene with OpenGL (shaders synth_scene.*.glsl) into float targets and reads
// the images back: linear colour with coverage, and linear metric range / z written by the
// fragment shader. Visibility uses a reversed float depth buffer (depth = near / z_eye, cleared
// to 0, test GREATER), whose values are never read back.
#include <memory>

#include "texel/core/camera.h"
#include "texel/core/image.h"
#include "texel/synth/scene.h"

namespace texel::synth {

class SceneRenderer {
 public:
  // Uploads the scene to the GPU of the current GL context.
  explicit SceneRenderer(const Scene& scene);
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // Colour camera at k (k.w x k.h): RGBA float, linear RGB premultiplied by coverage, alpha =
  // coverage, from supersample^2 samples per pixel (box filter). Row 0 at the top.
  ImageF color(const Intrinsics& k, const Mat4d& world_from_camera, int supersample) const;

  // Range sensor at k, one sample at each pixel centre: 2 channels (range along the ray from
  // the sensor origin, z along the optical axis), metres; 0 where nothing was hit.
  ImageF range(const Intrinsics& k, const Mat4d& world_from_sensor) const;

  // The largest image side the GL implementation renders in one pass.
  int max_size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// clip_from_camera for pinhole intrinsics, OpenGL camera axes, reversed depth with an infinite
// far plane and glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE). Image row v maps to window row v
// (the image is drawn upside down in GL's bottom-up convention), so read-back rows come out
// top first.
Mat4d clip_from_camera(const Intrinsics& k, double near);

}  // namespace texel::synth
