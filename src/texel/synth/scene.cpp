#include "texel/synth/scene.h"

#include <algorithm>
#include <cmath>

namespace texel::synth {

Aabb Scene::bounds() const {
  Aabb b;
  for (const Mesh& m : meshes)
    for (size_t i = 0; i + 2 < m.positions.size(); i += 3) b.add(Vec3d(m.positions[i], m.positions[i + 1], m.positions[i + 2]));
  return b;
}

size_t Scene::triangle_count() const {
  size_t n = 0;
  for (const Mesh& m : meshes) n += m.indices.size() / 3;
  return n;
}

ViewHint object_view_hint(const Aabb& bounds, double fov_rad, double fill) {
  ViewHint h;
  h.target = bounds.center();
  const double r = std::max(0.5 * bounds.size().norm(), 1e-6);
  // Distance at which the bounding sphere spans `fill` of the field of view.
  const double d = r / std::sin(0.5 * fov_rad * fill);
  // Ring cameras sit 0.35 d above the target; the horizontal radius keeps the distance near d.
  h.height = 0.35 * d;
  const double horiz = std::sqrt(d * d - h.height * h.height);
  h.radius_min = 0.9 * horiz;
  h.radius_max = 1.15 * horiz;
  // A full ring starting in front of the object (+Z, glTF's forward): a ring starting at +X
  // (azimuth 0) sees anything flat and facing +Z - a quad, a picture, a facade - exactly
  // edge-on from its first camera, and from every camera of a two-scan ring.
  h.az_min_deg = 90;
  h.az_max_deg = 450;
  h.polar_min_deg = 45;
  h.polar_max_deg = 80;
  return h;
}

}  // namespace texel::synth
