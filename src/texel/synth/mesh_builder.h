#pragma once
// Primitive meshes for scenes made in code. Texture coordinates are scaled by the surface's size
// in metres over `period` (metres per texture repeat), so texture detail has a fixed physical size.
#include "texel/synth/scene.h"

namespace texel::synth {

// A quad origin, origin + edge_u, origin + edge_u + edge_v, origin + edge_v (two triangles).
void add_quad(Scene& scene, const Vec3d& origin, const Vec3d& edge_u, const Vec3d& edge_v, double period, int material);

// A box of `size` centred at `center`, turned by `yaw` radians about +Y.
void add_box(Scene& scene, const Vec3d& center, const Vec3d& size, double yaw, double period, int material);

// A sphere; the texture wraps once around it (s = longitude, t = colatitude).
void add_sphere(Scene& scene, const Vec3d& center, double radius, int segments, int rings, int material);

// An upright cylinder standing on `base` (with caps); s wraps once around, t = height / period.
void add_cylinder(Scene& scene, const Vec3d& base, double radius, double height, int segments, double period,
                  int material);

}  // namespace texel::synth
