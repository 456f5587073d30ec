#include "texel/synth/mesh_builder.h"

#include <cmath>

#include "texel/core/error.h"

namespace texel::synth {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Appends to the scene's last mesh when it has the same material (fewer draw calls).
Mesh& mesh_for(Scene& scene, int material) {
  TEXEL_CHECK(material >= 0 && material < static_cast<int>(scene.materials.size()), "material index out of range");
  if (scene.meshes.empty() || scene.meshes.back().material != material) {
    scene.meshes.emplace_back();
    scene.meshes.back().material = material;
  }
  return scene.meshes.back();
}

uint32_t add_vertex(Mesh& m, const Vec3d& p, double s, double t) {
  const auto i = static_cast<uint32_t>(m.positions.size() / 3);
  for (int k = 0; k < 3; ++k) m.positions.push_back(static_cast<float>(p[k]));
  m.uvs.push_back(static_cast<float>(s));
  m.uvs.push_back(static_cast<float>(t));
  return i;
}

void add_tri(Mesh& m, uint32_t a, uint32_t b, uint32_t c) {
  m.indices.insert(m.indices.end(), {a, b, c});
}

}  // namespace

void add_quad(Scene& scene, const Vec3d& origin, const Vec3d& edge_u, const Vec3d& edge_v, double period, int material) {
  Mesh& m = mesh_for(scene, material);
  const double su = edge_u.norm() / period, sv = edge_v.norm() / period;
  const uint32_t a = add_vertex(m, origin, 0, 0);
  const uint32_t b = add_vertex(m, origin + edge_u, su, 0);
  const uint32_t c = add_vertex(m, origin + edge_u + edge_v, su, sv);
  const uint32_t d = add_vertex(m, origin + edge_v, 0, sv);
  add_tri(m, a, b, c);
  add_tri(m, a, c, d);
}

void add_box(Scene& scene, const Vec3d& center, const Vec3d& size, double yaw, double period, int material) {
  const Mat3d r = Eigen::AngleAxisd(yaw, Vec3d::UnitY()).toRotationMatrix();
  const Vec3d ex = r * Vec3d(size.x(), 0, 0), ey = r * Vec3d(0, size.y(), 0), ez = r * Vec3d(0, 0, size.z());
  const Vec3d lo = center - 0.5 * (ex + ey + ez);
  // Six faces, each as origin + two edges.
  add_quad(scene, lo, ex, ey, period, material);            // -z face
  add_quad(scene, lo + ez, ex, ey, period, material);       // +z face
  add_quad(scene, lo, ez, ey, period, material);            // -x face
  add_quad(scene, lo + ex, ez, ey, period, material);       // +x face
  add_quad(scene, lo, ex, ez, period, material);            // bottom
  add_quad(scene, lo + ey, ex, ez, period, material);       // top
}

void add_sphere(Scene& scene, const Vec3d& center, double radius, int segments, int rings, int material) {
  Mesh& m = mesh_for(scene, material);
  const auto first = static_cast<uint32_t>(m.positions.size() / 3);
  for (int j = 0; j <= rings; ++j) {
    const double theta = kPi * j / rings;  // colatitude
    for (int i = 0; i <= segments; ++i) {
      const double phi = 2 * kPi * i / segments;
      const Vec3d d(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
      add_vertex(m, center + radius * d, static_cast<double>(i) / segments, static_cast<double>(j) / rings);
    }
  }
  const auto row = static_cast<uint32_t>(segments + 1);
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) {
      const uint32_t a = first + static_cast<uint32_t>(j) * row + static_cast<uint32_t>(i);
      add_tri(m, a, a + row, a + row + 1);
      add_tri(m, a, a + row + 1, a + 1);
    }
}

void add_cylinder(Scene& scene, const Vec3d& base, double radius, double height, int segments, double period,
                  int material) {
  Mesh& m = mesh_for(scene, material);
  const auto first = static_cast<uint32_t>(m.positions.size() / 3);
  for (int i = 0; i <= segments; ++i) {
    const double phi = 2 * kPi * i / segments;
    const Vec3d d(std::cos(phi), 0, std::sin(phi));
    const double s = static_cast<double>(i) / segments;
    add_vertex(m, base + radius * d, s, 0);
    add_vertex(m, base + radius * d + Vec3d(0, height, 0), s, height / period);
  }
  for (int i = 0; i < segments; ++i) {
    const uint32_t a = first + 2 * static_cast<uint32_t>(i);
    add_tri(m, a, a + 1, a + 3);
    add_tri(m, a, a + 3, a + 2);
  }
  // Caps as fans around a centre vertex; texture coordinates from the cap's plane.
  for (const double y : {0.0, height}) {
    const uint32_t c = add_vertex(m, base + Vec3d(0, y, 0), 0.5, 0.5);
    for (int i = 0; i <= segments; ++i) {
      const double phi = 2 * kPi * i / segments;
      add_vertex(m, base + Vec3d(radius * std::cos(phi), y, radius * std::sin(phi)),
                 0.5 + radius * std::cos(phi) / period, 0.5 + radius * std::sin(phi) / period);
    }
    for (int i = 0; i < segments; ++i) add_tri(m, c, c + 1 + static_cast<uint32_t>(i), c + 2 + static_cast<uint32_t>(i));
  }
}

}  // namespace texel::synth
