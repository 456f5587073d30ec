#pragma once
// Export of tessellated scans as binary PLY meshes with vertex colours and normals
// (MeshLab and Blender open them).
#include <filesystem>
#include <vector>

#include "texel/model/texel_image.h"

namespace texel {

struct PlyExportOptions {
  bool per_scan = false;  // one file per scan (OUT's stem + "_<scan>.ply", the name made file-safe, the
                          // index where names clash), all put in place together, instead of one merged file
  bool silhouettes = false;  // boundary vertices half a cell outward, as the renderer draws them
                             // (model/boundary.h); else every vertex at its sample
};

// Returns the files written.
std::vector<std::filesystem::path> export_ply(const TexelModel& model, const std::filesystem::path& out,
                                              const PlyExportOptions& opts = {});

}  // namespace texel
