// The built-in synthetic scene: a room corner with textured objects (DESIGN.md §7).
#include "texel/synth/mesh_builder.h"
#include "texel/synth/procedural_texture.h"
#include "texel/synth/scene.h"

namespace texel::synth {

namespace {

int add_material(Scene& scene, Pattern pattern) {
  scene.textures.push_back(make_pattern_texture(pattern));
  Material m;
  m.texture = static_cast<int>(scene.textures.size()) - 1;
  scene.materials.push_back(m);
  return static_cast<int>(scene.materials.size()) - 1;
}

}  // namespace

Scene make_builtin_scene() {
  constexpr double kDeg = 3.14159265358979323846 / 180;
  Scene s;
  s.name = "builtin:room-corner";
  const int floor = add_material(s, Pattern::Parquet);
  const int back = add_material(s, Pattern::Bricks);
  const int left = add_material(s, Pattern::Dots);
  const int box_a = add_material(s, Pattern::Mosaic);
  const int box_b = add_material(s, Pattern::Stripes);
  const int globe = add_material(s, Pattern::Globe);
  const int drum = add_material(s, Pattern::Zigzag);
  const int pole = add_material(s, Pattern::Bands);
  const int frame = add_material(s, Pattern::Checker);

  // The corner is at the origin: floor y = 0, back wall z = 0, left wall x = 0; the open
  // quadrant (+x, +z) is where the cameras stand. Walls are 2.5 m high, 5 m long, so the
  // default cameras see no sky.
  add_quad(s, Vec3d(0, 0, 0), Vec3d(0, 0, 5), Vec3d(5, 0, 0), 1.0, floor);
  add_quad(s, Vec3d(0, 0, 0), Vec3d(5, 0, 0), Vec3d(0, 2.5, 0), 1.0, back);
  add_quad(s, Vec3d(0, 0, 0), Vec3d(0, 2.5, 0), Vec3d(0, 0, 5), 0.6, left);

  // Objects; the drum, the pole and the frame stand between the cameras and the objects behind.
  add_box(s, Vec3d(0.9, 0.3, 0.9), Vec3d(0.6, 0.6, 0.6), 20 * kDeg, 0.3, box_a);
  add_box(s, Vec3d(0.5, 0.5, 2.0), Vec3d(0.4, 1.0, 0.4), -10 * kDeg, 0.5, box_b);
  add_sphere(s, Vec3d(2.0, 0.35, 0.6), 0.35, 48, 24, globe);
  add_cylinder(s, Vec3d(1.8, 0, 1.7), 0.2, 0.7, 48, 0.4, drum);
  add_cylinder(s, Vec3d(2.3, 0, 1.2), 0.025, 1.6, 16, 0.4, pole);
  // A square frame of 4 cm bars, 0.8 m wide, facing the middle of the camera arc.
  const double yaw = -45 * kDeg, half = 0.4, bar = 0.04;
  const Vec3d fc(1.1, 0.5, 2.6);
  const Vec3d across = Eigen::AngleAxisd(yaw, Vec3d::UnitY()) * Vec3d(1, 0, 0);
  add_box(s, fc + Vec3d(0, half, 0), Vec3d(2 * half + bar, bar, bar), yaw, 0.2, frame);
  add_box(s, fc - Vec3d(0, half, 0), Vec3d(2 * half + bar, bar, bar), yaw, 0.2, frame);
  add_box(s, fc + half * across, Vec3d(bar, 2 * half, bar), yaw, 0.2, frame);
  add_box(s, fc - half * across, Vec3d(bar, 2 * half, bar), yaw, 0.2, frame);

  ViewHint& h = s.hint;
  h.target = Vec3d(1.2, 0.5, 1.2);
  h.radius_min = 2.4;
  h.radius_max = 3.2;
  h.height = 1.0;
  h.az_min_deg = 20;
  h.az_max_deg = 70;
  h.polar_min_deg = 60;
  h.polar_max_deg = 75;
  return s;
}

}  // namespace texel::synth
