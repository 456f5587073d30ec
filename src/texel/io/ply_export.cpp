#include "texel/io/ply_export.h"

#include <algorithm>
#include <cmath>
#include <cctype>
#include <cstring>
#include <memory>

#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/model/boundary.h"
#include "texel/model/free_space.h"
#include "texel/model/lod.h"
#include "texel/model/tessellate.h"

namespace fs = std::filesystem;

namespace texel {

namespace {

struct MeshBuffer {
  std::vector<float> xyz, nrm;
  std::vector<uint8_t> rgb;
  std::vector<uint32_t> tris;
};

// Bilinear sample of the sRGB colour image at a normalised texture coordinate.
void sample_color(const ImageU8& img, float s, float t, uint8_t out[3]) {
  if (img.empty()) {
    out[0] = out[1] = out[2] = 180;
    return;
  }
  const float x = std::clamp(s * img.w - 0.5f, 0.0f, img.w - 1.0f), y = std::clamp(t * img.h - 0.5f, 0.0f, img.h - 1.0f);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, img.w - 1), y1 = std::min(y0 + 1, img.h - 1);
  const float fx = x - x0, fy = y - y0;
  for (int c = 0; c < 3; ++c) {
    const float v = (1 - fy) * ((1 - fx) * img.at(x0, y0, c) + fx * img.at(x1, y0, c)) +
                    fy * ((1 - fx) * img.at(x0, y1, c) + fx * img.at(x1, y1, c));
    out[c] = static_cast<uint8_t>(std::clamp(v + 0.5f, 0.0f, 255.0f));
  }
}

// The triangles the renderer draws: samples with a colour, the discontinuity and free-space
// tests of DESIGN.md §4. With `silhouettes` the boundary vertices move as the renderer moves them
// (from its level 0's drawn triangles, model/boundary.h), keeping their sample's colour, as the
// renderer holds it in the reach.
void append_scan(MeshBuffer& b, const TexelImage& s, const FreeSpace& free_space, bool silhouettes) {
  // With `silhouettes` the triangles come from the LOD's level 0, which draws exactly tessellate's
  // (lod.h) and gives the drawn cells the moves need: the free-space test runs once.
  ScanMesh m = tessellate(s, silhouettes ? nullptr : &free_space);
  if (silhouettes && s.tessellable()) {
    LodLevel level0 = std::move(build_lod(s, 1, &free_space).front());
    const std::vector<uint8_t> moves = boundary_moves(level0, s.grid.w, s.grid.h);
    m.indices = std::move(level0.indices);
    m.triangle_reliability = std::move(level0.a_t);
    const Mat4d wfs = s.world_from_sensor();
    for (int v = 0; v < s.grid.h; ++v)
      for (int u = 0; u < s.grid.w; ++u) {
        const size_t i = s.index(u, v);
        if (moves[i] == kNotMoved || !s.valid(u, v)) continue;
        const Vec3d p = moved_ray(s, u, v, moves[i]) * static_cast<double>(s.range[i]);
        m.positions[i] = (wfs * p.homogeneous()).head<3>().cast<float>();
      }
  }
  const std::vector<uint8_t> coloured = coloured_samples(s);
  std::vector<uint32_t> kept;
  kept.reserve(m.indices.size());
  for (size_t t = 0; t + 2 < m.indices.size(); t += 3)
    if (coloured[m.indices[t]] && coloured[m.indices[t + 1]] && coloured[m.indices[t + 2]])
      kept.insert(kept.end(), m.indices.begin() + static_cast<std::ptrdiff_t>(t), m.indices.begin() + static_cast<std::ptrdiff_t>(t + 3));
  m.indices = std::move(kept);
  std::vector<int64_t> remap(m.positions.size(), -1);
  for (uint32_t i : m.indices) {
    if (remap[i] >= 0) continue;
    remap[i] = static_cast<int64_t>(b.xyz.size() / 3);
    for (int c = 0; c < 3; ++c) {
      b.xyz.push_back(m.positions[i][c]);
      b.nrm.push_back(m.normals[i][c]);
    }
    uint8_t rgb[3];
    sample_color(s.color, m.texcoords[i].x(), m.texcoords[i].y(), rgb);
    b.rgb.insert(b.rgb.end(), rgb, rgb + 3);
  }
  for (uint32_t i : m.indices) b.tris.push_back(static_cast<uint32_t>(remap[i]));
}

std::string encode_ply(const MeshBuffer& b, const std::string& comment) {
  const size_t nv = b.xyz.size() / 3, nf = b.tris.size() / 3;
  std::string data = fmt::format(
      "ply\nformat binary_little_endian 1.0\ncomment {}\nelement vertex {}\nproperty float x\nproperty float y\n"
      "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n"
      "property uchar green\nproperty uchar blue\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
      comment, nv, nf);
  data.reserve(data.size() + nv * 27 + nf * 13);
  auto put = [&](const void* p, size_t n) { data.append(static_cast<const char*>(p), n); };
  for (size_t i = 0; i < nv; ++i) {
    put(&b.xyz[3 * i], 12);
    put(&b.nrm[3 * i], 12);
    put(&b.rgb[3 * i], 3);
  }
  const uint8_t three = 3;
  for (size_t f = 0; f < nf; ++f) {
    put(&three, 1);
    for (int k = 0; k < 3; ++k) {
      const int32_t idx = static_cast<int32_t>(b.tris[3 * f + k]);
      put(&idx, 4);
    }
  }
  return data;
}

// A scan's name as part of a file name: path separators and other odd characters become '_'.
std::string file_safe(const std::string& name) {
  std::string out = name;
  for (char& ch : out)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.')) ch = '_';
  return out.empty() ? std::string("scan") : out;
}

}  // namespace

std::vector<fs::path> export_ply(const TexelModel& model, const fs::path& out, const PlyExportOptions& opts) {
  std::vector<fs::path> written;
  // PLY's float vertices resolve 2^-24 of a coordinate: 0.3 m at UTM's 5e6 m.
  const double widest = model.bounds.reach();
  if (widest > 1e5)
    spdlog::warn("{}: vertices lie up to {:.3g} m from the world origin, where PLY's float coordinates resolve only {:.2g} m "
                 "(subtract a common offset from the poses for a sharp mesh; renders are exact either way)",
                 out.string(), widest, widest * std::ldexp(1.0, -24));
  const FreeSpace free_space(model);
  if (opts.per_scan) {
    // Names: OUT's stem + "_<scan>.ply"; scans whose names clash (after making them file-safe)
    // get their index instead, so no file overwrites another.
    std::vector<std::string> names;
    for (const TexelImage& s : model.scans) names.push_back(file_safe(s.name));
    std::vector<bool> clash(names.size());
    for (size_t i = 0; i < names.size(); ++i) clash[i] = std::count(names.begin(), names.end(), names[i]) > 1;
    for (size_t i = 0; i < names.size(); ++i)
      if (clash[i]) names[i] = fmt::format("{:03d}", i);
    // Every file is staged before any is put in place: a failure leaves none of them (nor a mix
    // of new and older files).
    std::vector<fs::path> paths;
    for (size_t i = 0; i < model.scans.size(); ++i)
      paths.push_back(out.parent_path() / (out.stem().string() + "_" + names[i] + ".ply"));
    check_outputs_not_input(model, paths, "--ply");
    std::vector<std::unique_ptr<StagedFile>> staged;
    for (size_t i = 0; i < model.scans.size(); ++i) {
      MeshBuffer b;
      append_scan(b, model.scans[i], free_space, opts.silhouettes);
      const fs::path& p = paths[i];
      staged.push_back(std::make_unique<StagedFile>(p, encode_ply(b, "texel scan " + model.scans[i].name)));
      written.push_back(p);
    }
    std::vector<StagedFile*> files;
    for (auto& f : staged) files.push_back(f.get());
    commit_together(files);
  } else {
    check_output_not_input(model, out, "--ply");
    MeshBuffer b;
    for (const TexelImage& s : model.scans) append_scan(b, s, free_space, opts.silhouettes);
    write_file_atomic(out, encode_ply(b, fmt::format("texel model, {} scans", model.scans.size())));
    written.push_back(out);
  }
  return written;
}

}  // namespace texel
