#include "texel/render/gpu_scans.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <tuple>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/gpu/context.h"
#include "texel/gpu/limits.h"
#include "texel/model/boundary.h"
#include "texel/model/free_space.h"
#include "texel/model/reliability.h"
#include "texel/model/tessellate.h"

namespace texel::render {

namespace {

void put(float* dst, const Mat4d& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) dst[c * 4 + r] = static_cast<float>(m(r, c));  // column-major
}

// A well-spread colour per scan index (golden-ratio hues), linear light.
void id_color(int index, float* out) {
  const double h = std::fmod(index * 0.618033988749895, 1.0) * 6.0;
  const double x = 1 - std::abs(std::fmod(h, 2.0) - 1);
  double rgb[3] = {0, 0, 0};
  const int sector = static_cast<int>(h);
  const int order[6][3] = {{0, 1, 2}, {1, 0, 2}, {2, 0, 1}, {2, 1, 0}, {1, 2, 0}, {0, 2, 1}};
  rgb[order[sector][0]] = 1.0;
  rgb[order[sector][1]] = x;
  for (int c = 0; c < 3; ++c) {
    const double srgb = 0.25 + 0.7 * rgb[c];
    out[c] = static_cast<float>(std::pow((srgb + 0.055) / 1.055, 2.4));
  }
  out[3] = 1;
}

int mip_levels(int w, int h) { return 1 + static_cast<int>(std::floor(std::log2(std::max(w, h)))); }

// A scan whose range grid is too small to tessellate (under 2x2: load_dataset warned) is
// uploaded as a 2x2 grid without returns: it keeps its index, colour and parameters, has no
// triangles and empty bounds (culled in every view), like a scan with no valid depth.
TexelImage untessellable_placeholder(const TexelImage& s) {
  TexelImage p = s;
  p.grid.w = p.grid.h = 2;
  p.grid.pinhole.w = p.grid.pinhole.h = 2;
  p.range.assign(4, 0.0f);
  if (p.grid.model == DepthModel::Xyz) p.xyz_rays.assign(4, Vec3f::Zero());
  return p;  // theta kept: the scan's own angular pitch
}

// Sorts one level's triangles (and their a_t) into two parts, those with a_t = 1 and the rest
// (TileSlice), each tile after tile, so that each tile's part, and each run of neighbouring
// tiles', is one contiguous slice that a draw command with its own a_t base can draw. Returns
// where each part's tile starts: start[part * tiles + tile], 2 tiles + 1 entries.
std::vector<size_t> sort_by_tile(LodLevel& lv, int grid_w, const ScanBounds& b) {
  const size_t tiles = b.tile_lo.size(), count = lv.a_t.size();
  const auto w = static_cast<uint32_t>(grid_w);
  std::vector<size_t> slot(count);  // part * tiles + tile
  std::vector<size_t> start(2 * tiles + 1, 0);
  for (size_t t = 0; t < count; ++t) {
    const uint32_t* v = &lv.indices[3 * t];
    const uint32_t u0 = std::min({v[0] % w, v[1] % w, v[2] % w}), v0 = std::min({v[0] / w, v[1] / w, v[2] / w});
    // The tile's box holds the samples up to its far border: a triangle must not reach beyond
    // (one that wrapped around a grid would).
    const uint32_t u1 = std::max({v[0] % w, v[1] % w, v[2] % w}), v1 = std::max({v[0] / w, v[1] / w, v[2] / w});
    TEXEL_CHECK(u1 <= (u0 / kTileCells + 1) * kTileCells && v1 <= (v0 / kTileCells + 1) * kTileCells,
                "a triangle spans more than one tile");
    const size_t part = lv.a_t[t] < 1.0f ? 1 : 0;  // negative: a corner moves (prepare_scan)
    slot[t] = part * tiles + static_cast<size_t>(tile_of(b, static_cast<int>(u0), static_cast<int>(v0)));
    ++start[slot[t] + 1];
  }
  for (size_t k = 0; k < 2 * tiles; ++k) start[k + 1] += start[k];
  std::vector<uint32_t> indices(3 * count);
  std::vector<float> a_t(count);
  std::vector<size_t> next(start.begin(), start.end() - 1);
  for (size_t t = 0; t < count; ++t) {
    const size_t to = next[slot[t]]++;
    std::copy_n(&lv.indices[3 * t], 3, &indices[3 * to]);
    a_t[to] = lv.a_t[t];
  }
  lv.indices = std::move(indices);
  lv.a_t = std::move(a_t);
  return start;
}

// What one scan's upload computes on the CPU, independent of every other scan (so scans are
// prepared in parallel and uploaded in order).
struct PreparedScan {
  std::vector<float> range;    // 0 where no return, negative where the sample moves (boundary.h)
  std::vector<int8_t> normals; // RGBA8 snorm; w holds the sample's move code (boundary.h) / 127
  std::vector<uint16_t> cells0;  // level 0's cells as the shaders read them (upload_scan)
  std::vector<float> rays;     // xyz grids: RGBA32F
  ScanBounds bounds;
  std::vector<LodLevel> lod;   // each level's triangles sorted by tile
  std::vector<std::vector<size_t>> tile_start;  // per level: sort_by_tile
  bool uncoloured = false;  // some sample with a return has no colour (coloured_samples)
};

PreparedScan prepare_scan(const TexelImage& s, int levels, const FreeSpace& free_space, bool rays) {
  PreparedScan p;
  const size_t samples = static_cast<size_t>(s.grid.w) * s.grid.h;
  p.range.resize(samples);
  for (size_t i = 0; i < samples; ++i) p.range[i] = is_return(s.range[i]) ? s.range[i] : 0.0f;
  const std::vector<Vec3f> normals = estimate_normals(s);
  p.normals.assign(samples * 4, 0);
  for (size_t i = 0; i < samples; ++i)
    for (int c = 0; c < 3; ++c) p.normals[4 * i + c] = static_cast<int8_t>(std::lround(normals[i][c] * 127.0f));
  if (rays) {
    p.rays.assign(samples * 4, 0.0f);
    for (size_t i = 0; i < samples; ++i)
      for (int c = 0; c < 3; ++c) p.rays[4 * i + c] = s.xyz_rays[i][c];
  }
  p.bounds = scan_bounds(s, normals, levels);
  const std::vector<uint8_t> coloured = coloured_samples(s);
  for (size_t i = 0; i < samples && !p.uncoloured; ++i) p.uncoloured = is_return(s.range[i]) && !coloured[i];
  p.lod = build_lod(s, levels, &free_space);
  TEXEL_CHECK(static_cast<int>(p.lod.size()) == levels, "LOD levels of one group must agree");
  // Boundary vertices move half a cell outward (boundary.h). The shaders find a moved sample by its
  // negative range and its move in the normal's w. A triangle with a moved corner stores its a_t
  // negated and so is drawn with the shader variant that reads a_t (sort_by_tile): the passes that
  // rank a fragment ask whether it lies in a reach only there. Level 0's cells hold, in place of the
  // child a_t (1 at level 0), which neighbours' triangles reach over them (bits 3..11, bit 7 the
  // cell's own moved corner; reached_cells): the projective walk searches
  // those (projective.frag.glsl).
  const std::vector<uint8_t> moves = boundary_moves(p.lod[0], s.grid.w, s.grid.h);
  if (rays) {
    // An xyz grid's rays are no function of the grid position: a moved sample's ray (moved_ray,
    // extrapolated from its neighbours') goes into the rays texture, where the vertex shader reads it.
    const size_t w = static_cast<size_t>(s.grid.w);
    for (size_t i = 0; i < samples; ++i) {
      if (moves[i] == kNotMoved || !is_return(s.range[i])) continue;
      const Vec3d moved = moved_ray(s, static_cast<int>(i % w), static_cast<int>(i / w), moves[i]);
      for (int c = 0; c < 3; ++c) p.rays[4 * i + c] = static_cast<float>(moved[c]);
    }
  }
  for (size_t i = 0; i < samples; ++i) {
    p.normals[4 * i + 3] = static_cast<int8_t>(moves[i]);
    if (moves[i] != kNotMoved && p.range[i] > 0.0f) p.range[i] = -p.range[i];
  }
  for (LodLevel& lv : p.lod)
    for (size_t t = 0; t < lv.a_t.size(); ++t)
      if (triangle_moves(moves, &lv.indices[3 * t])) lv.a_t[t] = -lv.a_t[t];
  const std::vector<uint16_t> reached = reached_cells(p.lod, moves, s.grid.w, s.grid.h);
  if (spdlog::should_log(spdlog::level::debug)) {
    const size_t moved = samples - static_cast<size_t>(std::count(moves.begin(), moves.end(), kNotMoved));
    const size_t cells = static_cast<size_t>(std::count_if(reached.begin(), reached.end(), [](uint16_t r) { return r != 0; }));
    spdlog::debug("{}: {} boundary samples move, {} cells are reached", s.name, moved, cells);
  }
  const LodLevel& l0 = p.lod[0];
  p.cells0.resize(l0.cells.size());
  for (size_t k = 0; k < l0.cells.size(); ++k)
    p.cells0[k] = static_cast<uint16_t>((l0.cells[k] & 3u) | (reached[k] << 3));
  for (LodLevel& lv : p.lod) p.tile_start.push_back(sort_by_tile(lv, s.grid.w, p.bounds));
  return p;
}

// Uploads a prepared scan's range, normals, rays and cells into its layer of the group's textures
// and appends its triangles (every level, tile after tile) to the group's element buffer and the
// a_t buffer, one attribute row per non-empty tile.
void upload_scan(ScanGroup& g, GLsizei layer, int index, const PreparedScan& p, ScanMemory& mem,
                 std::vector<uint32_t>& indices, std::vector<float>& a_t, std::vector<int32_t>& attribs) {
  const size_t samples = static_cast<size_t>(g.grid_w) * g.grid_h;
  const int pad = 1 << (g.levels - 1);
  glTextureSubImage3D(g.range.id(), 0, 0, 0, layer, g.grid_w, g.grid_h, 1, GL_RED, GL_FLOAT, p.range.data());
  glTextureSubImage3D(g.normals.id(), 0, 0, 0, layer, g.grid_w, g.grid_h, 1, GL_RGBA, GL_BYTE, p.normals.data());
  if (g.rays)
    glTextureSubImage3D(g.rays.id(), 0, 0, 0, layer, g.grid_w, g.grid_h, 1, GL_RGBA, GL_FLOAT, p.rays.data());
  mem.textures += samples * (4 + 4 + (g.rays ? 16 : 0));
  for (int L = 0; L < g.levels; ++L) {
    const LodLevel& lv = p.lod[static_cast<size_t>(L)];
    const std::vector<size_t>& start = p.tile_start[static_cast<size_t>(L)];
    glTextureSubImage3D(g.cells.id(), L, 0, 0, layer, lv.w, lv.h, 1, GL_RED_INTEGER, GL_UNSIGNED_SHORT,
                        L == 0 ? p.cells0.data() : lv.cells.data());
    mem.textures += static_cast<size_t>((g.grid_w + pad) >> L) * ((g.grid_h + pad) >> L) * 2;
    ScanTriangles& tri = g.triangles[static_cast<size_t>(layer)][static_cast<size_t>(L)];
    const size_t tiles = (start.size() - 1) / 2, ones = start[tiles];
    const size_t index_base = indices.size(), a_t_base = a_t.size();
    tri.first_index = static_cast<GLuint>(index_base);
    tri.index_count = static_cast<GLuint>(lv.indices.size());
    tri.a_t_count = static_cast<GLuint>(lv.a_t.size() - ones);
    indices.insert(indices.end(), lv.indices.begin(), lv.indices.end());
    a_t.insert(a_t.end(), lv.a_t.begin() + static_cast<std::ptrdiff_t>(ones), lv.a_t.end());  // the rest's only
    TEXEL_CHECK(a_t.size() < (size_t{1} << 31) && indices.size() < (size_t{1} << 32), "too many triangles for 32-bit indices");
    tri.tiles.assign(tiles, TileSlice{});
    for (size_t k = 0; k < tiles; ++k) {
      TileSlice& ts = tri.tiles[k];
      for (size_t part = 0; part < 2; ++part) {
        const size_t from = start[part * tiles + k], to = start[part * tiles + k + 1];
        ts.first_index[part] = static_cast<GLuint>(index_base + 3 * from);
        ts.index_count[part] = static_cast<GLuint>(3 * (to - from));
      }
      if (ts.indices() == 0) continue;
      ts.instance = static_cast<GLuint>(attribs.size() / 4);
      attribs.insert(attribs.end(), {index, static_cast<int32_t>(a_t_base + start[tiles + k] - ones), L, 0});
      mem.params += 4 * sizeof(int32_t);
    }
    mem.triangles += lv.indices.size() * sizeof(uint32_t) + (lv.a_t.size() - ones) * sizeof(float);
    if (L == 0) mem.triangle_count = lv.a_t.size();  // every triangle, whatever its a_t
  }
}

}  // namespace

// `gpu_from_world`: the render origin's offset (GpuScans::render_origin), applied in double.
ScanGpu scan_params(const TexelImage& s, int layer, int index, int group, const Mat4d& gpu_from_world) {
  ScanGpu p{};
  const Mat4d wfs = gpu_from_world * s.world_from_sensor();
  const Mat4d sfw = wfs.inverse();
  put(p.world_from_sensor, wfs);
  put(p.sensor_from_world, sfw);
  put(p.color_from_world, s.color_from_depth * sfw);
  if (s.grid.model == DepthModel::Spherical) {
    const auto& g = s.grid.sphere;
    const double v[4] = {g.az_min, g.az_max, g.el_min, g.el_max};
    for (int i = 0; i < 4; ++i) p.grid[i] = static_cast<float>(v[i]);
  } else {
    const auto& k = s.grid.pinhole;
    const double v[4] = {k.fx, k.fy, k.cx, k.cy};
    for (int i = 0; i < 4; ++i) p.grid[i] = static_cast<float>(v[i]);
  }
  const Intrinsics& c = s.color_intrinsics;
  const double ck[4] = {c.fx, c.fy, c.cx, c.cy};
  const double dk[4] = {c.distortion.k1, c.distortion.k2, c.distortion.k3, c.distortion.k4};
  for (int i = 0; i < 4; ++i) {
    p.color_k[i] = static_cast<float>(ck[i]);
    p.dist_k[i] = static_cast<float>(dk[i]);
  }
  p.dist_p[0] = static_cast<float>(c.distortion.p1);
  p.dist_p[1] = static_cast<float>(c.distortion.p2);
  p.dist_p[2] = 1.0f / static_cast<float>(std::max(1, s.color.w));
  p.dist_p[3] = 1.0f / static_cast<float>(std::max(1, s.color.h));
  const Vec3d o = (gpu_from_world * s.sensor_origin().homogeneous()).head<3>();
  for (int i = 0; i < 3; ++i) p.origin[i] = static_cast<float>(o[i]);
  p.origin[3] = static_cast<float>(s.theta);
  p.noise[0] = static_cast<float>(s.noise.sigma0);
  p.noise[1] = static_cast<float>(s.noise.sigma1);
  p.noise[2] = static_cast<float>(group);  // the colour pass draws one group at a time
  // The lens's fold radius (undistorted): beyond it a point has no colour (scan_has_color).
  const double fold = c.distortion.any() ? c.distortion.fold_radius() : 1e30;
  p.noise[3] = static_cast<float>(std::min(fold, 1e30));
  id_color(index, p.id_color);
  p.info[0] = static_cast<int32_t>(s.grid.model);
  p.info[1] = layer;
  p.info[2] = s.grid.w;
  p.info[3] = s.grid.h;
  return p;
}

// How many scans of one key (depth model, grid and colour size) share a group's texture arrays:
// up to the layer limit, and no more than the driver creates one array for (llvmpipe: 2 GiB per
// texture, so about 190 colour images of 1920x1080 with their mip levels), asked by proxy before
// anything is allocated. TEXEL_GROUP_LAYERS=N caps it further (tests of many-group models).
template <class Key>
size_t layers_per_group(const Key& key, size_t count, int max_layers, const TexelImage& first) {
  const auto [model, gw, gh, cw, ch] = key;
  const int levels = lod_level_count(gw, gh), pad = 1 << (levels - 1), color_levels = mip_levels(cw, ch);
  auto fits = [&](int layers) {
    return gpu::texture_fits(GL_R32F, gw, gh, layers) && gpu::texture_fits(GL_RGBA8_SNORM, gw, gh, layers) &&
           gpu::texture_fits(GL_R16UI, gw + pad, gh + pad, layers, levels) &&
           gpu::texture_fits(GL_SRGB8_ALPHA8, cw, ch, layers, color_levels) &&
           (model != static_cast<int>(DepthModel::Xyz) || gpu::texture_fits(GL_RGBA32F, gw, gh, layers));
  };
  int hi = static_cast<int>(std::min<size_t>(count, static_cast<size_t>(std::max(1, max_layers))));
  if (const char* cap = std::getenv("TEXEL_GROUP_LAYERS")) {
    char* end = nullptr;
    const long n = std::strtol(cap, &end, 10);
    if (end == cap || *end || n < 1) throw Error(fmt::format("TEXEL_GROUP_LAYERS: '{}' is not a layer count >= 1", cap));
    hi = static_cast<int>(std::min<long>(hi, n));
  }
  if (fits(hi)) return static_cast<size_t>(hi);
  if (!fits(1))
    fail(first.color_path, fmt::format("one scan's textures ({}x{} range grid, {}x{} colour) are more than the GPU "
                                       "creates for one texture", gw, gh, cw, ch));
  int lo = 1;  // fits(lo), !fits(hi)
  while (hi - lo > 1) {
    const int mid = lo + (hi - lo) / 2;
    (fits(mid) ? lo : hi) = mid;
  }
  spdlog::info("scans of {}x{} colour: {} per texture array (the GPU's per-texture limit)", cw, ch, lo);
  return static_cast<size_t>(lo);
}

Mat4d GpuScans::gpu_from_world() const {
  Mat4d m = Mat4d::Identity();
  m.block<3, 1>(0, 3) = -origin_;
  return m;
}

GpuScans::GpuScans(const TexelModel& model, const std::vector<int>& no_evidence) {
  StageTimer timer("upload scans");
  // Always from the model's centre: float's precision is relative to the coordinates, so a
  // threshold on the distance from the origin would let a small scene a few km out shred (a 6 cm
  // room at 9 km rendered at 20 dB against the same room at the origin, before this).
  if (!model.bounds.empty()) origin_ = model.bounds.center();
  const FreeSpace free_space(model, no_evidence);
  const size_t n = model.scans.size();
  static_assert(static_cast<int>(DepthModel::Pinhole) == 0 && static_cast<int>(DepthModel::Spherical) == 1 &&
                static_cast<int>(DepthModel::Xyz) == 2, "scan_common.glsl codes depth models 0, 1, 2");
  GLint max_layers = 256, max_size = 4096;
  glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &max_layers);
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);

  std::map<size_t, TexelImage> placeholders;  // scans too small to tessellate, by index
  for (size_t i = 0; i < n; ++i)
    if (!model.scans[i].tessellable()) placeholders.emplace(i, untessellable_placeholder(model.scans[i]));
  auto scan = [&](size_t i) -> const TexelImage& {
    const auto it = placeholders.find(i);
    return it == placeholders.end() ? model.scans[i] : it->second;
  };

  // Group scans by what their texture arrays must share.
  using Key = std::tuple<int, int, int, int, int>;
  std::map<Key, std::vector<int>> by_key;
  std::vector<Key> order;
  for (size_t i = 0; i < n; ++i) {
    const TexelImage& s = scan(i);
    if (s.color.empty()) fail(s.color_path, "scan has no colour image");
    if (std::max({s.grid.w, s.grid.h, s.color.w, s.color.h}) > max_size)
      fail(s.color_path, fmt::format("image larger than the GPU's texture limit {}", max_size));
    const Key k{static_cast<int>(s.grid.model), s.grid.w, s.grid.h, s.color.w, s.color.h};
    auto& list = by_key[k];
    if (list.empty()) order.push_back(k);
    list.push_back(static_cast<int>(i));
  }

  // Before allocating: will it fit where the driver says how much is free? (An upper estimate:
  // textures, and all levels' triangles at 1.5x the full grid's two per cell.)
  int64_t estimate = 0;
  for (size_t i = 0; i < n; ++i) {
    const TexelImage& s = scan(i);
    const int64_t samples = int64_t{s.grid.w} * s.grid.h;
    estimate += samples * (8 + 3 + (s.grid.model == DepthModel::Xyz ? 16 : 0)) + int64_t{s.color.w} * s.color.h * 16 / 3 +
                samples * 3 * 16;
  }
  gpu::check_fits(estimate, fmt::format("uploading {} scans", n).c_str());

  std::vector<ScanGpu> params(n);
  memory_.assign(n, ScanMemory{});
  bounds_.assign(n, ScanBounds{});
  std::vector<float> a_t;  // every scan's surviving triangles with a_t < 1, group by group, level by level
  // Per tile of each scan and level (TileSlice::instance): scan index, triangle base, level, unused.
  std::vector<int32_t> attribs;
  double sigma_ref = std::numeric_limits<double>::infinity();
  for (const Key& key : order) {
    const std::vector<int>& all = by_key[key];
    const size_t per_group = layers_per_group(key, all.size(), max_layers, scan(static_cast<size_t>(all.front())));
    for (size_t first = 0; first < all.size(); first += per_group) {
      ScanGroup g;
      g.model = static_cast<DepthModel>(std::get<0>(key));
      std::tie(std::ignore, g.grid_w, g.grid_h, g.color_w, g.color_h) = key;
      g.scans.assign(all.begin() + first, all.begin() + std::min(all.size(), first + per_group));
      const GLsizei layers = static_cast<GLsizei>(g.scans.size());
      g.levels = lod_level_count(g.grid_w, g.grid_h);
      g.range = gpu::make_texture(GL_TEXTURE_2D_ARRAY);
      glTextureStorage3D(g.range.id(), 1, GL_R32F, g.grid_w, g.grid_h, layers);
      g.normals = gpu::make_texture(GL_TEXTURE_2D_ARRAY);
      glTextureStorage3D(g.normals.id(), 1, GL_RGBA8_SNORM, g.grid_w, g.grid_h, layers);
      // Cells of every level as mip levels; the base is padded so each level's corner grid
      // ((n - 1) / 2^L + 1) fits its mip.
      const int pad = 1 << (g.levels - 1);
      g.cells = gpu::make_texture(GL_TEXTURE_2D_ARRAY);
      glTextureStorage3D(g.cells.id(), g.levels, GL_R16UI, g.grid_w + pad, g.grid_h + pad, layers);
      g.color = gpu::make_texture(GL_TEXTURE_2D_ARRAY);
      const int levels = mip_levels(g.color_w, g.color_h);
      glTextureStorage3D(g.color.id(), levels, GL_SRGB8_ALPHA8, g.color_w, g.color_h, layers);
      if (g.model == DepthModel::Xyz) {
        g.rays = gpu::make_texture(GL_TEXTURE_2D_ARRAY);
        glTextureStorage3D(g.rays.id(), 1, GL_RGBA32F, g.grid_w, g.grid_h, layers);
      }
      for (GLuint t : {g.range.id(), g.normals.id(), g.rays.id(), g.cells.id()}) {
        if (!t) continue;
        glTextureParameteri(t, GL_TEXTURE_MIN_FILTER, t == g.cells.id() ? GL_NEAREST_MIPMAP_NEAREST : GL_NEAREST);
        glTextureParameteri(t, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
      }
      glTextureParameteri(g.cells.id(), GL_TEXTURE_MAX_LEVEL, g.levels - 1);
      glTextureParameteri(g.color.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
      glTextureParameteri(g.color.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTextureParameteri(g.color.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      glTextureParameteri(g.color.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
      gpu::check_gl("allocating scan textures");

      std::vector<uint32_t> indices;
      g.triangles.assign(g.scans.size(), std::vector<ScanTriangles>(static_cast<size_t>(g.levels)));
      glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
      // Scans are prepared a few at a time in parallel (the CPU work: normals, bounds, the LOD
      // pyramid and its discontinuity and free-space tests), then uploaded in order.
      const auto chunk = static_cast<GLsizei>(std::clamp(2 * tbb::this_task_arena::max_concurrency(), 2, 16));
      std::vector<PreparedScan> prepared;
      for (GLsizei first_layer = 0; first_layer < layers; first_layer += chunk) {
        const GLsizei chunk_end = std::min(layers, first_layer + chunk);
        prepared.assign(static_cast<size_t>(chunk_end - first_layer), PreparedScan{});
        tbb::parallel_for(first_layer, chunk_end, [&](GLsizei layer) {
          prepared[static_cast<size_t>(layer - first_layer)] =
              prepare_scan(scan(static_cast<size_t>(g.scans[layer])), g.levels, free_space, static_cast<bool>(g.rays));
        });
        for (GLsizei layer = first_layer; layer < chunk_end; ++layer) {
          PreparedScan& prep = prepared[static_cast<size_t>(layer - first_layer)];
          const int index = g.scans[layer];
          const TexelImage& s = scan(static_cast<size_t>(index));
          ScanMemory& mem = memory_[static_cast<size_t>(index)];
          upload_scan(g, layer, index, prep, mem, indices, a_t, attribs);
          const GLenum format = s.color.c == 4 ? GL_RGBA : s.color.c == 1 ? GL_RED : GL_RGB;
          TEXEL_CHECK(s.color.c == 1 || s.color.c == 3 || s.color.c == 4, "colour must have 1, 3 or 4 channels");
          glTextureSubImage3D(g.color.id(), 0, 0, 0, layer, g.color_w, g.color_h, 1, format, GL_UNSIGNED_BYTE,
                              s.color.data.data());
          params[index] = scan_params(s, layer, index, static_cast<int>(groups_.size()), gpu_from_world());
          mem.textures += static_cast<size_t>(g.color_w) * g.color_h * 4 * 4 / 3;
          mem.params += sizeof(ScanGpu);  // plus its attribute rows (upload_scan)
          sigma_ref = std::min(sigma_ref, s.noise.total(model.r_1, s.theta));
          uncoloured_ = uncoloured_ || prep.uncoloured;
          distorted_ = distorted_ || s.color_intrinsics.distortion.any();
          bounds_[static_cast<size_t>(index)] = std::move(prep.bounds);
          prep = PreparedScan{};  // its memory goes before the next chunk's
        }
      }
      glGenerateTextureMipmap(g.color.id());

      g.elements = gpu::make_buffer();
      if (indices.empty()) indices.push_back(0);  // a buffer's storage may not be empty
      glNamedBufferStorage(g.elements.id(), static_cast<GLsizeiptr>(indices.size() * sizeof(uint32_t)), indices.data(), 0);
      groups_.push_back(std::move(g));
    }
  }
  sigma_ref_ = std::isfinite(sigma_ref) ? sigma_ref : 1.0;
  params_ = gpu::make_buffer();
  glNamedBufferStorage(params_.id(), static_cast<GLsizeiptr>(std::max<size_t>(1, n) * sizeof(ScanGpu)), params.data(), 0);
  if (a_t.empty()) a_t.push_back(0);  // an SSBO may not be empty
  const gpu::Limits limits = gpu::query_limits();
  // The passes' layers keep an a_t index in 28 bits (scan_common.glsl kReachShift).
  const int64_t a_t_limit = std::min<int64_t>(limits.max_texture_buffer_texels, int64_t{1} << 28);
  if (static_cast<int64_t>(a_t.size()) > a_t_limit)
    throw Error(fmt::format("the model's {} triangles with a_t < 1 or a moved corner (all levels of detail) exceed the limit of {} "
                            "(the GPU's buffer texture texels, at most 2^28; drop scans or use smaller grids)",
                            a_t.size(), a_t_limit));
  if (static_cast<int64_t>(n * sizeof(ScanGpu)) > limits.max_ssbo_bytes)
    throw Error(fmt::format("{} scans' parameters exceed the GPU's storage block limit", n));
  triangle_a_t_ = gpu::make_buffer();
  glNamedBufferStorage(triangle_a_t_.id(), static_cast<GLsizeiptr>(a_t.size() * sizeof(float)), a_t.data(), 0);
  triangle_a_t_texture_ = gpu::make_texture(GL_TEXTURE_BUFFER);
  glTextureBuffer(triangle_a_t_texture_.id(), GL_R32F, triangle_a_t_.id());
  if (attribs.empty()) attribs.assign(4, 0);
  scan_attribs_ = gpu::make_buffer();
  glNamedBufferStorage(scan_attribs_.id(), static_cast<GLsizeiptr>(attribs.size() * sizeof(int32_t)), attribs.data(), 0);
  vao_ = gpu::make_vertex_array();
  glVertexArrayVertexBuffer(vao_.id(), 0, scan_attribs_.id(), 0, 4 * sizeof(int32_t));
  glVertexArrayBindingDivisor(vao_.id(), 0, 1);  // one value per instance, from baseInstance on
  glVertexArrayAttribIFormat(vao_.id(), 0, 4, GL_INT, 0);
  glVertexArrayAttribBinding(vao_.id(), 0, 0);
  glEnableVertexArrayAttrib(vao_.id(), 0);
  gpu::check_gl("uploading scans");
  spdlog::info("uploaded {} scans in {} groups", n, groups_.size());
}

void GpuScans::bind(const ScanGroup& g) const {
  const GLuint units[4] = {g.range.id(), g.normals.id(), g.rays ? g.rays.id() : g.range.id(), g.color.id()};
  glBindTextures(0, 4, units);
  glBindTextureUnit(8, g.cells.id());
}

}  // namespace texel::render
