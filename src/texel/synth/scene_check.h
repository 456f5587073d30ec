#pragma once
// Checks of a scene file before assimp reads it. For glTF and GLB, of the JSON: assimp answers most damaged
// containers with "No suitable reader found", and it reads some spec breaks without a word (a
// byteStride of 2, a VEC2 POSITION, a short node matrix, a zero quaternion), drawing a scene that
// is not the file's. These checks name the file and the broken part instead.
#include <cstddef>
#include <filesystem>

namespace texel::synth {

// Throws texel::Error "FILE: ..." when a .gltf/.glb file is not glTF 2.x, requires an extension
// texel cannot apply, or breaks the rules of the parts texel draws: buffers, buffer views and
// accessors (indices in range, strides, bounds, the types of POSITION, TEXCOORD_n and indices)
// and nodes (indices, matrix, translation, rotation as a unit quaternion, scale). For OBJ, a vertex
// line ("v", "vt", "vn") must hold numbers, and a face may have up to kMaxObjFaceCorners corners
// (assimp's ear clipping takes quadratic time: one face of 300,000 corners took 110 s). Other files pass.
void check_scene_file(const std::filesystem::path& file);

constexpr int kMaxObjFaceCorners = 10000;
// Levels of a glTF node hierarchy (assimp walks it recursively; 30,000 overflowed its stack).
constexpr size_t kMaxNodeDepth = 1000;

}  // namespace texel::synth
