#pragma once
// A scene for the synthesiser: triangle meshes in world coordinates (metres, +Y up) with unlit,
// view-independent base colour (factor times an sRGB texture times the vertex colours, as glTF
// defines it), so ground truth is one function of the surface point. Made in code (the built-in
// room corner) or imported with assimp.
#include <filesystem>
#include <string>
#include <vector>

#include "texel/core/image.h"
#include "texel/core/types.h"

namespace texel::synth {

struct Texture {
  ImageU8 rgba;          // RGBA8, sRGB colour, row 0 = texture coordinate t = 0
  bool repeat = true;    // wrap mode (false: clamp to edge)
};

struct Material {
  Eigen::Vector4f base_color = Eigen::Vector4f::Ones();  // linear RGB factor, alpha
  int texture = -1;                                      // index into Scene::textures, -1 = none
  float alpha_cutoff = -1;                               // glTF MASK: discard below; < 0 = opaque
  int uv_set = 0;                                        // the texture's coordinate set (TEXCOORD_n)
};

struct Mesh {
  std::vector<float> positions;  // xyz per vertex, world frame
  std::vector<float> uvs;        // st per vertex (t down, glTF convention); empty = no texture
  std::vector<float> colors;     // linear RGBA per vertex (glTF COLOR_0, PLY/OBJ colours); empty = white
  std::vector<uint32_t> indices; // triangles
  int material = 0;
};

// Where cameras should go: the pose generators read this so that any scene gets sensible views.
struct ViewHint {
  Vec3d target = Vec3d::Zero();   // look-at point
  double radius_min = 1, radius_max = 1;  // horizontal distance of ring cameras from the target
  double height = 0.3;            // camera height above the target (ring)
  double az_min_deg = 0, az_max_deg = 360;  // allowed azimuths (about +Y, 0 = +X, 90 = +Z)
  double polar_min_deg = 40, polar_max_deg = 80;  // cap: angle from +Y of the view direction
  bool full_ring() const { return az_max_deg - az_min_deg >= 359.999; }
};

struct Scene {
  std::string name;
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  ViewHint hint;

  Aabb bounds() const;
  size_t triangle_count() const;
};

// The built-in scene: a room corner (floor and two walls) with boxes, a sphere, a cylinder, a
// thin pole and a thin frame, each with its own high-frequency procedural texture, some
// occluding others from the default cameras.
Scene make_builtin_scene();

// Imports a glTF / GLB / OBJ (or any format assimp reads) with its base-colour textures, node
// transforms applied. A folder is searched for one such file. Throws texel::Error naming the file.
Scene load_scene(const std::filesystem::path& path);

// A view hint for an object-like scene: orbit its bounding sphere so it fills about
// `fill` of the smaller field of view `fov_rad`; a full ring whose first camera is in front
// (azimuth 90 = +Z, the glTF forward direction).
ViewHint object_view_hint(const Aabb& bounds, double fov_rad, double fill = 0.8);

}  // namespace texel::synth
