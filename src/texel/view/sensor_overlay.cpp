#include "texel/view/sensor_overlay.h"

#include <algorithm>

namespace texel::view {

namespace {
// A distinct colour per scan (golden-angle hue), also used for the scan's frustum.
Eigen::Vector3f scan_colour(size_t i) {
  const float h = std::fmod(static_cast<float>(i) * 0.618034f, 1.0f) * 6.0f;
  const float x = 1 - std::abs(std::fmod(h, 2.0f) - 1);
  Eigen::Vector3f c = h < 1 ? Eigen::Vector3f(1, x, 0) : h < 2 ? Eigen::Vector3f(x, 1, 0) : h < 3 ? Eigen::Vector3f(0, 1, x)
                    : h < 4 ? Eigen::Vector3f(0, x, 1) : h < 5 ? Eigen::Vector3f(x, 0, 1) : Eigen::Vector3f(1, 0, x);
  return 0.3f * Eigen::Vector3f::Ones() + 0.7f * c;
}
}  // namespace

SensorOverlay::SensorOverlay(const TexelModel& model) : program_({"view_lines.vert.glsl", "view_lines.frag.glsl"}) {
  std::vector<float> v;  // x y z r g b per vertex, 2 vertices per line
  const double size = std::max(model.bounds.size().norm(), 1e-3);
  near_ = size * 1e-3;
  far_ = size * 100;
  // Vertices relative to the model's centre (in double first), as the renderer's are far from
  // the origin: in float world coordinates the frusta would snap to 0.5 m at UTM's 5e6 m.
  if (!model.bounds.empty()) origin_ = model.bounds.center();
  auto line = [&](const Vec3d& a, const Vec3d& b, const Eigen::Vector3f& c) {
    for (const Vec3d* p : {&a, &b}) {
      const Vec3d q = *p - origin_;
      v.insert(v.end(), {float(q.x()), float(q.y()), float(q.z()), c.x(), c.y(), c.z()});
    }
  };
  for (size_t i = 0; i < model.scans.size(); ++i) {
    const TexelImage& s = model.scans[i];
    const Intrinsics& k = s.color_intrinsics;
    const Mat4d& m = s.world_from_color;
    const double depth = size * 0.08;
    const Vec3d o = m.block<3, 1>(0, 3);
    Vec3d corners[4];
    const double us[4] = {0, double(k.w), double(k.w), 0}, vs[4] = {0, 0, double(k.h), double(k.h)};
    for (int c = 0; c < 4; ++c) corners[c] = (m * (k.ray(us[c], vs[c]) * depth).homogeneous()).head<3>();
    const Eigen::Vector3f col = scan_colour(i);
    for (int c = 0; c < 4; ++c) {
      line(o, corners[c], col);
      line(corners[c], corners[(c + 1) % 4], col);
    }
    line(s.sensor_origin(), o, Eigen::Vector3f(1, 1, 1));  // depth sensor to colour camera (lidar beside camera)
  }
  count_ = static_cast<int>(v.size() / 6);
  vertices_ = gpu::make_buffer();
  glNamedBufferStorage(vertices_.id(), static_cast<GLsizeiptr>(std::max<size_t>(v.size(), 1) * sizeof(float)),
                       v.empty() ? nullptr : v.data(), 0);
  vao_ = gpu::make_vertex_array();
  glVertexArrayVertexBuffer(vao_.id(), 0, vertices_.id(), 0, 6 * sizeof(float));
  glEnableVertexArrayAttrib(vao_.id(), 0);
  glEnableVertexArrayAttrib(vao_.id(), 1);
  glVertexArrayAttribFormat(vao_.id(), 0, 3, GL_FLOAT, GL_FALSE, 0);
  glVertexArrayAttribFormat(vao_.id(), 1, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float));
  glVertexArrayAttribBinding(vao_.id(), 0, 0);
  glVertexArrayAttribBinding(vao_.id(), 1, 0);
}

void SensorOverlay::draw(const CameraView& view, unsigned target_fbo) {
  if (count_ == 0) return;
  Mat4d world_from_local = Mat4d::Identity();
  world_from_local.block<3, 1>(0, 3) = origin_;
  const Mat4d clip_from_world = clip_from_camera(view.intrinsics, near_, far_) * view.world_from_camera.inverse() * world_from_local;
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, target_fbo);
  glViewport(0, 0, view.intrinsics.w, view.intrinsics.h);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  program_.use();
  program_.set("u_clip_from_world", Eigen::Matrix4f(clip_from_world.cast<float>()));
  glBindVertexArray(vao_.id());
  glDrawArrays(GL_LINES, 0, count_);
  glBindVertexArray(0);
}

}  // namespace texel::view
