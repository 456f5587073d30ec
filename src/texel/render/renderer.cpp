// The frame: a geometry pass (front surface, or the colour of direct modes), for best / blend
// the compositor's accumulation, then the resolve that downsamples the supersamples.
#include "texel/render/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <spdlog/spdlog.h>

#include "texel/core/plural.h"
#include "texel/core/error.h"
#include "texel/gpu/context.h"
#include "texel/render/compositor.h"
#include "texel/render/fragment_lists.h"
#include "texel/render/frame.h"
#include "texel/render/lens_warp.h"
#include "texel/render/scan_select.h"
#include "texel/render/view_math.h"

namespace texel::render {

struct Renderer::Impl {
  gpu::Context& ctx;
  const TexelModel& model;
  std::optional<GpuScans> scans;        // empty only while a new exclusion set is being uploaded
  std::vector<int> evidence_excluded;  // the scans `scans` was uploaded without free-space evidence from
  Shaders shaders;
  FrameTargets targets;
  gpu::VertexArray vao = gpu::make_vertex_array();
  gpu::Query covered_query = gpu::make_query(GL_SAMPLES_PASSED);
  gpu::Buffer frame_ubo, draw_list, commands, scan_levels;
  size_t draw_list_capacity = 0, commands_capacity = 0, scan_levels_capacity = 0;
  FrameStats stats;
  bool covered_pending = false;  // covered_query's result not read into stats yet (read_covered)
  bool scans_in_ubo = false;
  std::unique_ptr<CompositorPass> lists = make_lists_compositor();  // keeps its buffers between frames
  std::optional<LensWarp> warp;  // the last distorted view's (its maps depend on the intrinsics only)
  double eye_pixel_scale = 1;    // canvas pixels per output pixel and axis (a lens's canvas, render())

  Impl(gpu::Context& c, const TexelModel& m) : ctx(c), model(m), scans(std::in_place, (c.make_current(), m)) {
    // The scans' parameters as a uniform block when they fit one (scan_common.glsl says why).
    GLint max_block = 0;
    glGetIntegerv(GL_MAX_UNIFORM_BLOCK_SIZE, &max_block);
    const size_t n = std::max<size_t>(1, m.scans.size());
    scans_in_ubo = n * sizeof(ScanGpu) <= static_cast<size_t>(max_block);
    std::vector<std::string> defines;
    if (scans_in_ubo) defines.push_back(fmt::format("SCANS_UBO {}", n));
    // Where some sample lacks a colour, its scan's triangles are clipped to the colour camera's
    // frustum (COLOR_CLIP: four clip distances, exact for an undistorted camera). The
    // per-fragment test (COLOR_TEST, scan_has_color) only where such a camera has a lens: its
    // discard costs the geometry passes their early depth test (llvmpipe: the default mode took
    // 1.9x as long on ICL with it).
    if (scans->has_uncoloured()) defines.push_back("COLOR_CLIP 1");
    if (scans->needs_color_test()) defines.push_back("COLOR_TEST 1");
    // The code for a depth model that no scan has is left out (scan_common.glsl is_spherical).
    const auto uses = [&m](DepthModel d) {
      return std::any_of(m.scans.begin(), m.scans.end(), [d](const TexelImage& s) { return s.grid.model == d; });
    };
    if (!uses(DepthModel::Spherical)) defines.push_back("NO_SPHERICAL 1");
    if (!uses(DepthModel::Xyz)) defines.push_back("NO_XYZ 1");
    shaders.set_common_defines(std::move(defines));
    frame_ubo = gpu::make_buffer();
    glNamedBufferStorage(frame_ubo.id(), sizeof(FrameUniforms), nullptr, GL_DYNAMIC_STORAGE_BIT);
  }

  // An excluded scan must not shape the others either: their triangles are dropped where other
  // scans see through them (model/free_space.h), so a new exclusion set uploads them again.
  // Throws on an index outside the model.
  void use_exclusions(std::vector<int> excluded) {
    for (int k : excluded)
      if (k < 0 || k >= static_cast<int>(model.scans.size()))
        throw Error(fmt::format("--exclude-scan {}: the model has {} (0-based)", k, counted(model.scans.size(), "scan")));
    std::sort(excluded.begin(), excluded.end());
    excluded.erase(std::unique(excluded.begin(), excluded.end()), excluded.end());
    if (scans && excluded == evidence_excluded) return;
    // The old upload goes first, so a model near the GPU's memory never holds two.
    scans.reset();
    scans.emplace(model, excluded);
    evidence_excluded = std::move(excluded);
  }

  // The scans drawn this frame, group by group, each at its level of detail (scan_select.h).
  std::vector<GroupDraw> plan(const CameraView& view, const RenderOptions& opts, bool composite) {
    use_exclusions(opts.exclude_scans);
    const std::vector<ScanChoice> choice = select_scans(scans->bounds(), view, opts, composite);
    stats = FrameStats{};
    covered_pending = false;  // a query not read for the last frame is dropped with it
    stats.levels.assign(model.scans.size(), -1);
    std::vector<int> list;
    std::vector<int> levels(std::max<size_t>(1, model.scans.size()), 0);
    std::vector<DrawElementsCommand> cmds;
    std::vector<GroupDraw> draws;
    for (const ScanGroup& g : scans->groups()) {
      GroupDraw d{&g, static_cast<int>(list.size()), 0, static_cast<int>(cmds.size()), 0};
      std::vector<DrawElementsCommand> part[2];  // the group's commands for a_t = 1, then the rest's
      for (size_t layer = 0; layer < g.scans.size(); ++layer) {
        const int s = g.scans[layer];
        const ScanChoice& c = choice[static_cast<size_t>(s)];
        if (!c.drawn) {
          if (c.why != ScanChoice::Why::Excluded) ++stats.scans_culled;
          continue;
        }
        const int level = std::min(c.level, g.levels - 1);
        list.push_back(s);
        levels[static_cast<size_t>(s)] = level;
        stats.levels[static_cast<size_t>(s)] = level;
        ++stats.scans_drawn;
        stats.walk_cells += c.walk_cells;
        const ScanTriangles& t = g.triangles[layer][static_cast<size_t>(level)];
        const size_t before = stats.triangles;
        ScanCommands sc;
        for (int k = 0; k < 2; ++k) {
          sc.first[k] = static_cast<int>(part[k].size());
          add_tile_runs(t, c.tiles, k, part[k], stats.triangles);
          sc.count[k] = static_cast<int>(part[k].size()) - sc.first[k];
        }
        d.scan_commands.push_back(sc);
        spdlog::debug("scan {}: level {} of {}, {} of {} triangles in view ({} with a_t < 1 or a moved corner in all)", s, level,
                      g.levels, stats.triangles - before, t.index_count / 3, t.a_t_count);
      }
      for (ScanCommands& sc : d.scan_commands) {
        sc.first[0] += d.first_command;
        sc.first[1] += d.first_command + static_cast<int>(part[0].size());
      }
      d.ones_commands = static_cast<int>(part[0].size());
      for (const auto& p : part) cmds.insert(cmds.end(), p.begin(), p.end());
      d.count = static_cast<int>(list.size()) - d.offset;
      d.commands = static_cast<int>(cmds.size()) - d.first_command;
      draws.push_back(d);
    }
    if (cmds.empty()) cmds.push_back({});
    upload(commands, commands_capacity, cmds);
    if (list.empty()) list.push_back(0);  // an SSBO may not be empty
    upload(draw_list, draw_list_capacity, list);
    upload(scan_levels, scan_levels_capacity, levels);
    return draws;
  }

  // One command per run of neighbouring tiles in view, for the tiles' part `part` (TileSlice;
  // empty tiles neither start nor break a run: their slices are empty, so the run stays contiguous).
  static void add_tile_runs(const ScanTriangles& t, const std::vector<uint8_t>& visible, int part,
                            std::vector<DrawElementsCommand>& cmds, size_t& triangles) {
    bool open = false;
    for (size_t k = 0; k < t.tiles.size(); ++k) {
      const TileSlice& ts = t.tiles[k];
      const GLuint n = ts.index_count[part];
      if (!visible[k]) {
        open = open && n == 0;
        continue;
      }
      if (n == 0) continue;
      triangles += n / 3;
      if (open) cmds.back().count += n;
      else cmds.push_back({n, 1, ts.first_index[part], 0, ts.instance});
      open = true;
    }
  }

  // Grows `buffer` when needed and writes `data` to its start.
  template <class T>
  static void upload(gpu::Buffer& buffer, size_t& capacity, const std::vector<T>& data) {
    if (data.size() > capacity || !buffer) {
      buffer = gpu::make_buffer();
      capacity = std::max<size_t>(data.size(), 64);
      glNamedBufferStorage(buffer.id(), static_cast<GLsizeiptr>(capacity * sizeof(T)), nullptr, GL_DYNAMIC_STORAGE_BIT);
    }
    glNamedBufferSubData(buffer.id(), 0, static_cast<GLsizeiptr>(data.size() * sizeof(T)), data.data());
  }

  void upload_frame(const CameraView& view, const RenderOptions& opts, int ss) {
    const Intrinsics k = view.intrinsics.scaled_to(view.intrinsics.w * ss, view.intrinsics.h * ss);
    // Relative to the render origin (GpuScans::render_origin), in double before the cast: the
    // clip matrix's depth row then holds far - (the origin's z-depth), of the model's size.
    const Mat4d view_from_world = view.world_from_camera.inverse() * scans->gpu_from_world().inverse();
    const DepthRange depth = depth_range(scans->bounds(), view.world_from_camera, opts.exclude_scans);
    const Mat4d lens = render::clip_from_camera(k, depth.near, depth.far);
    const Mat4d clip = lens * view_from_world;
    FrameUniforms u{};
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) {
        u.clip_from_world[c * 4 + r] = static_cast<float>(clip(r, c));
        u.view_from_world[c * 4 + r] = static_cast<float>(view_from_world(r, c));
      }
    const Vec3d eye = view.world_from_camera.block<3, 1>(0, 3) - scans->render_origin();
    for (int i = 0; i < 3; ++i) u.eye[i] = static_cast<float>(eye[i]);
    u.view[0] = static_cast<float>(view.intrinsics.fy / eye_pixel_scale);  // f_eye of the output pixels
    u.view[1] = static_cast<float>(k.fy);
    u.view[2] = static_cast<float>(scans->sigma_ref());
    u.view[3] = static_cast<float>(ss);
    const ReliabilityParams& p = opts.reliability;
    const double e[4] = {p.alpha, p.beta, p.gamma, p.delta};
    for (int i = 0; i < 4; ++i) u.rel_exp[i] = static_cast<float>(e[i]);
    u.rel_tau[0] = static_cast<float>(p.k_tau);
    u.rel_tau[1] = static_cast<float>(p.c_tau);
    u.rel_tau[2] = static_cast<float>(opts.reliability_term);
    u.rel_tau[3] = static_cast<float>(depth.model_near);
    // What full-screen passes need to rebuild a point from its depth near the model, not from the
    // eye (view_ray.glsl): a far eye's position and z-depth keep only ~1e-7 of their size.
    u.depth[0] = static_cast<float>(depth.near);
    u.depth[1] = static_cast<float>(depth.far - depth.near);
    u.depth[2] = static_cast<float>(depth.near * (depth.far - depth.near));
    u.lens[0] = static_cast<float>(lens(0, 0));
    u.lens[1] = static_cast<float>(lens(1, 1));
    u.lens[2] = static_cast<float>(lens(0, 2));
    u.lens[3] = static_cast<float>(lens(1, 2));
    u.origin_view[0] = static_cast<float>(view_from_world(0, 3));
    u.origin_view[1] = static_cast<float>(view_from_world(1, 3));
    u.origin_view[2] = static_cast<float>(-depth.near - view_from_world(2, 3));
    const Eigen::Vector3f bg = srgb_to_linear(opts.background);
    for (int i = 0; i < 3; ++i) u.background[i] = bg[i];
    glNamedBufferSubData(frame_ubo.id(), 0, sizeof u, &u);
    glBindBufferBase(GL_UNIFORM_BUFFER, 0, frame_ubo.id());
    if (scans_in_ubo) glBindBufferBase(GL_UNIFORM_BUFFER, 1, scans->params());
    else glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, scans->params());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, draw_list.id());
    glBindTextureUnit(9, scans->triangle_reliability());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, scan_levels.id());
  }

  void read_covered() {
    if (!covered_pending) return;
    ctx.make_current();
    GLuint64 covered = 0;
    glGetQueryObjectui64v(covered_query.id(), GL_QUERY_RESULT, &covered);
    stats.covered_samples = static_cast<size_t>(covered);
    covered_pending = false;
  }

  // Everything up to the resolve; returns the frame's passes' shared state.
  void frame(const CameraView& view, const RenderOptions& opts, GLuint target_fbo, bool opaque) {
    const int w = view.intrinsics.w, h = view.intrinsics.h;
    if (w <= 0 || h <= 0) throw Error(fmt::format("view '{}' has no image size", view.name));
    const int ss = samples_per_axis(opts.samples);
    ctx.make_current();
    targets.ensure(w, h, ss);
    const bool composite = opts.mode == Mode::Best || opts.mode == Mode::Blend || opts.mode == Mode::Xray;
    std::vector<GroupDraw> draws = plan(view, opts, composite);  // may upload the scans again: before *scans
    Frame f{*scans, shaders, targets, opts, std::move(draws), vao.id(), commands.id(), &stats};
    upload_frame(view, opts, ss);

    // Reverse z (depth 1 at the near plane, 0 at the far one, planes that hug the model): float
    // depth keeps the model's depths precise however far the eye is.
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glDisable(GL_SCISSOR_TEST);
    glViewport(0, 0, w * ss, h * ss);
    const float zero[4] = {0, 0, 0, 0};
    const float depth_far = 0;
    const int direct = opts.mode == Mode::ScanId ? 1 : opts.mode == Mode::Reliability ? 2 : 0;
    // Default and the front pass write no colour (scan.frag.glsl); the colour pass fills g2 where
    // the front is (the resolve reads g2 nowhere else).
    const bool color_pass = composite || direct == 0;
    const GLenum buffers[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
    const int geometry_buffers = color_pass ? 2 : 3;
    glNamedFramebufferDrawBuffers(targets.geometry.id(), geometry_buffers, buffers);
    for (int i = 0; i < geometry_buffers; ++i) glClearNamedFramebufferfv(targets.geometry.id(), GL_COLOR, i, zero);
    glClearNamedFramebufferfv(targets.geometry.id(), GL_DEPTH, 0, &depth_far);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, targets.geometry.id());
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    glDepthMask(GL_TRUE);
    // best / blend with the passes compositor in one geometry pass: when every drawn scan has a
    // layer, each is drawn into its own (its nearest front-facing fragment per supersample) and
    // the front is the nearest of them; the compositor then ranks the same layers (compositor.cpp).
    const int drawn = stats.scans_drawn;
    // One memory query per frame (layers_that_fit reads the free memory).
    if (composite && opts.mode != Mode::Xray) f.layers_fit = targets.layers_that_fit(opts.layer_budget_mib);
    stats.layers_fit = composite && opts.mode != Mode::Xray && drawn > 0 && drawn <= f.layers_fit;
    f.layers_drawn = stats.layers_fit &&
                     (opts.compositor == Compositor::Passes || opts.compositor == Compositor::Auto);
    // The frame's only group with drawn scans, if there is one (its draw-list slice then starts at
    // 0, as composite_from_layers's layer k = entry k needs): its one full-screen pass does the
    // front, the colour and the ranking.
    const GroupDraw* only = nullptr;
    int groups_drawn = 0;
    for (const GroupDraw& d : f.draws)
      if (d.count > 0) only = (++groups_drawn, &d);
    const bool one_pass_composite = f.layers_drawn && groups_drawn == 1;
    if (f.layers_drawn) {
      targets.ensure_layers(drawn, f.layers_fit);
      for (const GroupDraw& d : f.draws) draw_layers(f, d, 0, d.count, d.offset);
      glDisable(GL_DEPTH_TEST);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, targets.geometry.id());
      if (one_pass_composite) {
        const GLenum g0_g2[3] = {GL_COLOR_ATTACHMENT0, GL_NONE, GL_COLOR_ATTACHMENT2};
        glNamedFramebufferDrawBuffers(targets.geometry.id(), 3, g0_g2);
        // It keeps the covered supersamples, as the colour pass does (FrameStats::covered_samples).
        glBeginQuery(GL_SAMPLES_PASSED, covered_query.id());
        composite_from_layers(f, *only);
        glEndQuery(GL_SAMPLES_PASSED);
        covered_pending = true;
        stats.compositor = Compositor::Passes;
        stats.layer_bytes = targets.layer_bytes();
      } else {
        front_from_layers(f, drawn);
      }
    } else {
      if (direct == 2) {  // reliability reads a_t
        for (const GroupDraw& d : f.draws) draw_group_a_t(f, "PASS_DIRECT", {"DIRECT_MODE 2"}, d);
      } else {
        const gpu::Program& geometry = composite
            ? scan_program(shaders, "PASS_FRONT")
            : scan_program(shaders, "PASS_DIRECT", {fmt::format("DIRECT_MODE {}", direct)});
        for (const GroupDraw& d : f.draws) draw_group(f, geometry, d);
      }
    }

    if (color_pass && opts.mode != Mode::Xray && !one_pass_composite) {
      glDisable(GL_DEPTH_TEST);
      glDepthMask(GL_FALSE);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, targets.color.id());
      const GLuint front[2] = {targets.g0.id(), targets.g1.id()};
      glBindTextures(4, 2, front);
      const gpu::Program& p = shaders.get({"fullscreen.vert.glsl", "color.frag.glsl"});
      // The pass keeps exactly the covered supersamples, once each over the groups: their count
      // is what the compositors' per-sample work scales with (choose_compositor).
      if (composite) glBeginQuery(GL_SAMPLES_PASSED, covered_query.id());
      for (const GroupDraw& d : f.draws) {
        if (d.count == 0) continue;
        f.scans.bind(*d.group);
        p.use();
        p.set("u_group", static_cast<int>(d.group - f.scans.groups().data()));
        glBindVertexArray(vao.id());
        glDrawArrays(GL_TRIANGLES, 0, 3);
      }
      if (composite) {
        glEndQuery(GL_SAMPLES_PASSED);
        covered_pending = true;
        // auto needs the count now (a wait for the colour pass); otherwise it is read only if
        // someone asks for the frame's stats, after the frame.
        if (opts.compositor == Compositor::Auto && !f.layers_drawn) read_covered();
      }
      glDepthMask(GL_TRUE);
    }

    if (composite && !one_pass_composite) {
      glClearNamedFramebufferfv(targets.accumulation.id(), GL_COLOR, 0, zero);
      glClearNamedFramebufferfv(targets.accumulation.id(), GL_COLOR, 1, zero);
      glClearNamedFramebufferfv(targets.accumulation.id(), GL_DEPTH, 0, &depth_far);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, targets.accumulation.id());
      const GLuint front[2] = {targets.g0.id(), targets.g1.id()};
      glBindTextures(4, 2, front);
      accumulation_state(opts.mode);
      Compositor c = opts.mode == Mode::Xray ? Compositor::Lists : opts.compositor;
      if (c == Compositor::Auto) c = choose_compositor(stats);
      stats.compositor = c;
      if (c == Compositor::Lists) lists->accumulate(f);
      else make_compositor(c)->accumulate(f);
      if (c == Compositor::Passes)
        stats.layer_bytes = targets.layer_bytes();
      glDisable(GL_BLEND);
    }

    // Resolve into the output size.
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_TRUE);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, target_fbo ? target_fbo : targets.output.id());
    glViewport(0, 0, w, h);
    std::vector<std::string> defines;
    if (composite && !one_pass_composite) defines.push_back("COMPOSITE");  // else g2 holds the result
    if (opts.mode == Mode::Blend) defines.push_back("BLEND");
    if (opts.mode == Mode::Xray) defines.push_back("XRAY");
    if (opts.mode == Mode::ScanId) defines.push_back("LABELS");
    const gpu::Program& resolve = shaders.get({"fullscreen.vert.glsl", "resolve.frag.glsl"}, defines);
    const GLuint inputs[4] = {targets.g0.id(), targets.g1.id(), targets.g2.id(), targets.accum.id()};
    glBindTextures(4, 4, inputs);
    glBindTextureUnit(3, targets.accum_t.id());
    resolve.use();
    resolve.set("u_ss", ss);
    resolve.set("u_background", srgb_to_linear(opts.background));
    resolve.set("u_opaque", opaque ? 1 : 0);
    glBindVertexArray(vao.id());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindTextures(0, 8, nullptr);
    glClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
    gpu::check_gl("rendering a frame");
  }

  // One frame into the offscreen target, read back (rows top-down).
  RenderResult render_pinhole(const CameraView& view, const RenderOptions& opts) {
    frame(view, opts, 0, false);
    glFinish();
    RenderResult r;
    const int w = view.intrinsics.w, h = view.intrinsics.h;
    ImageU8 rgba(w, h, 4);
    ImageF depth(w, h, 1);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glGetTextureImage(targets.out_color.id(), 0, GL_RGBA, GL_UNSIGNED_BYTE, static_cast<GLsizei>(rgba.data.size()),
                      rgba.data.data());
    glGetTextureImage(targets.out_depth.id(), 0, GL_RED, GL_FLOAT,
                      static_cast<GLsizei>(depth.data.size() * sizeof(float)), depth.data.data());
    gpu::check_gl("reading the frame back");
    // GL rows run bottom-up; images top-down.
    r.rgba = ImageU8(w, h, 4);
    r.depth = ImageF(w, h, 1);
    for (int y = 0; y < h; ++y) {
      std::copy_n(rgba.row(h - 1 - y), static_cast<size_t>(w) * 4, r.rgba.row(y));
      std::copy_n(depth.row(h - 1 - y), static_cast<size_t>(w), r.depth.row(y));
    }
    return r;
  }
};

void check_exclusions(const TexelModel& model, const std::vector<int>& exclude_scans) {
  const int n = static_cast<int>(model.scans.size());
  for (int k : exclude_scans)
    if (k < 0 || k >= n)
      throw Error(fmt::format("--exclude-scan {}: the model has {} (0-based)", k, counted(static_cast<size_t>(n), "scan")));
  std::vector<int> ex = exclude_scans;
  std::sort(ex.begin(), ex.end());
  ex.erase(std::unique(ex.begin(), ex.end()), ex.end());
  if (n > 0 && static_cast<int>(ex.size()) >= n)
    throw Error(n == 1 ? std::string("--exclude-scan leaves out the model's only scan: nothing to draw")
                       : fmt::format("--exclude-scan leaves out all {} scans of the model: nothing to draw", n));
}

Renderer::Renderer(gpu::Context& ctx, const TexelModel& model) : impl_(std::make_unique<Impl>(ctx, model)) {}
Renderer::~Renderer() {
  if (impl_) impl_->ctx.make_current();
}

RenderResult Renderer::render(const CameraView& view, const RenderOptions& opts) {
  // The user's options, at the entry points (render, draw): a lens canvas's frame runs with
  // options derived from them, which need no check of their own.
  check_options(opts);
  // Before the clock: a new exclusion set's upload is not frame time.
  impl_->ctx.make_current();
  impl_->use_exclusions(opts.exclude_scans);  // plan() then finds it done
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count(); };
  if (!view.intrinsics.distortion.any()) {
    RenderResult r = impl_->render_pinhole(view, opts);
    r.gpu_ms = elapsed();
    return r;
  }
  // A distorting eye (lens_warp.h): its pinhole canvas, resampled through the lens. The
  // supersamples become the warp's sub-samples (S x S per pixel, each bilinear on a canvas S times
  // as dense, drawn with one sample): the same count, box-filtered as the resolve's, where one
  // bilinear sample of an anti-aliased canvas would blur the image by about half a pixel.
  const int ss = samples_per_axis(opts.samples);
  const Intrinsics& k = view.intrinsics;
  if (k.w < 1 || k.h < 1 || int64_t{k.w} * ss > 16384 || int64_t{k.h} * ss > 16384)
    throw Error(fmt::format("render size {}x{} with {}x{} samples exceeds the largest lens canvas, 16384 per axis",
                            k.w, k.h, ss, ss));
  if (!impl_->warp || !(impl_->warp->output == k) || impl_->warp->oversample != ss) {
    impl_->warp = plan_lens_warp(k, ss);
    const size_t n = static_cast<size_t>(k.w) * k.h * ss * ss;
    if (impl_->warp->no_ray == n)
      throw Error(fmt::format("view '{}': its lens distortion has no inverse anywhere in the {}x{} image (it folds "
                              "before the image's centre pixel ray)", view.name, k.w, k.h));
    if (impl_->warp->no_ray > 0)
      spdlog::warn("view '{}': its lens distortion folds inside the image: {:.1f} % of it has no ray and stays "
                   "uncovered", view.name, 100.0 * double(impl_->warp->no_ray) / double(n));
  }
  CameraView pinhole = view;
  pinhole.intrinsics = impl_->warp->pinhole;
  // Canvas pixels per output pixel (S, times the canvas's density factor): LOD and the compliance
  // window's pixel footprint stay in output pixels, as without a lens.
  const double scale = pinhole.intrinsics.fy / k.fy;
  RenderOptions canvas_opts = opts;
  canvas_opts.samples = 1;
  canvas_opts.lod_pixels = opts.lod_pixels * scale;
  struct ScaleForThisFrame {  // back to 1 however the frame ends
    double& s;
    ~ScaleForThisFrame() { s = 1; }
  } restore{impl_->eye_pixel_scale = scale};
  const RenderResult pin = impl_->render_pinhole(pinhole, canvas_opts);
  // scan-id colours are labels: each sub-sample takes its nearest canvas pixel's.
  RenderResult r = apply_lens_warp(*impl_->warp, pin, opts.background, opts.mode == Mode::ScanId);
  r.gpu_ms = elapsed();
  return r;
}

void Renderer::draw(const CameraView& view, const RenderOptions& opts, unsigned target_fbo) {
  check_options(opts);
  impl_->frame(view, opts, target_fbo, true);
}

const FrameStats& Renderer::last_frame() const {
  impl_->read_covered();
  return impl_->stats;
}
size_t Renderer::gpu_bytes(size_t scan) const { return impl_->scans ? impl_->scans->bytes(scan) : 0; }
const TexelModel& Renderer::model() const { return impl_->model; }

}  // namespace texel::render
