#pragma once
// Sensor positions and colour-camera frusta of every scan, drawn as lines over the scene.
#include "texel/gpu/gl_objects.h"
#include "texel/gpu/shader.h"
#include "texel/model/texel_image.h"

namespace texel::view {

class SensorOverlay {
 public:
  explicit SensorOverlay(const TexelModel& model);
  void draw(const CameraView& view, unsigned target_fbo);

 private:
  gpu::Program program_;
  gpu::Buffer vertices_;
  gpu::VertexArray vao_;
  int count_ = 0;
  double near_ = 0.01, far_ = 100;
  Vec3d origin_ = Vec3d::Zero();  // the vertices are relative to it (the model's centre)
};

}  // namespace texel::view
