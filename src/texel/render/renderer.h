#pragma once
// The texel model renderer (DESIGN.md §3-6): scans on the GPU, per-fragment reliability,
// range compliance, best / blend texture, behind a compositor interface.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "texel/core/image.h"
#include "texel/gpu/context.h"
#include "texel/model/reliability.h"
#include "texel/model/texel_image.h"

namespace texel::render {

enum class Mode { Default, ScanId, Reliability, Best, Blend, Xray };
// Auto: per frame, whichever of projective and passes the cost model expects to be faster
// (choose_compositor in compositor.h).
enum class Compositor { Auto, Projective, Passes, Lists };
// Which quantity `reliability` mode shows in false colour.
enum class ReliabilityTerm { W, Normal, Pov, Range, Triangle };

const char* to_string(Mode m);
const char* to_string(Compositor c);
const char* to_string(ReliabilityTerm t);
std::optional<Mode> parse_mode(const std::string& s);
std::optional<Compositor> parse_compositor(const std::string& s);
std::optional<ReliabilityTerm> parse_reliability_term(const std::string& s);

struct RenderOptions {
  Mode mode = Mode::Blend;                      // blend by default
  Compositor compositor = Compositor::Auto;  // the faster one for the frame
  ReliabilityParams reliability;                // DESIGN.md §4 defaults
  ReliabilityTerm reliability_term = ReliabilityTerm::W;
  int samples = 4;                              // anti-aliasing samples per pixel (1 = off)
  Eigen::Vector3f background = Eigen::Vector3f::Zero();  // sRGB 0..1, alpha 0 where uncovered
  std::vector<int> exclude_scans;               // leave-one-out
  // Screen-adaptive level of detail (issue 7): each scan drawn at the coarsest level whose cells
  // stay under lod_pixels output pixels where it is nearest to the eye.
  bool lod = true;
  double lod_pixels = 1.5;
  // ... except in a frame whose drawn scans have at most this many triangles at full resolution
  // (scan_select.cpp: too few to be worth coarsening), which draws them all at level 0.
  size_t lod_min_triangles = size_t(1) << 17;
  int max_scans = 0;                            // keep the K most reliable scans per view; 0 = all
  // xray (on the lists): every fragment front to back at this opacity, or the number of
  // fragments per pixel in false colour.
  float xray_opacity = 0.35f;
  bool xray_complexity = false;
  // The lists compositor's node memory may grow to this (MiB); beyond it a frame fails with an
  // error rather than dropping fragments.
  double list_budget_mib = 2048;
  // The passes compositor's per-scan layers (12 bytes per supersample and scan) may take this
  // (MiB): when every drawn scan fits, best / blend take one geometry pass; beyond it the scans
  // are drawn a second time, a batch of layers at a time.
  double layer_budget_mib = 1024;
};

// Throws texel::Error (one line) for values out of range. Renderer::render calls it too.
void check_options(const RenderOptions& opts);

// Supersamples per axis of `samples` per pixel (1, 4, 9, 16: check_options).
int samples_per_axis(int samples);

// The commands' check of --exclude-scan against the model, before any work: an index outside it,
// or a set that leaves no scan to draw (every image would be the background), is an error.
void check_exclusions(const TexelModel& model, const std::vector<int>& exclude_scans);

struct RenderResult {
  ImageU8 rgba;        // straight alpha, sRGB, row 0 at the top
  ImageF depth;        // z-depth (metres along the view axis), 0 where uncovered
  double gpu_ms = 0;   // wall time of the frame, glFinish fenced
};

// What the last frame drew (for bench, the viewer's panel and tests).
struct FrameStats {
  int scans_drawn = 0, scans_culled = 0;
  Compositor compositor = Compositor::Auto;  // best / blend: the one that ran (auto resolved)
  size_t triangles = 0;         // triangles submitted
  size_t covered_samples = 0;   // best / blend: supersamples with a front (counted by the colour pass)
  double walk_cells = 0;        // the drawn scans' ScanChoice::walk_cells, summed (choose_compositor)
  bool layers_fit = false;      // best / blend: every drawn scan fits a passes layer (one geometry pass)
  size_t layer_bytes = 0;       // passes: the per-scan layers held (0 for the other compositors)
  std::vector<int> levels;      // per scan: LOD level drawn, -1 when not drawn
  size_t list_nodes = 0;        // lists: fragments stored (0 for the other compositors)
  size_t list_capacity = 0;     // lists: nodes the buffer holds
  size_t list_bytes = 0;        // lists: node buffer + head pointers
  int list_retries = 0;         // lists: frames re-rendered after growing the buffer
  size_t pixels_truncated = 0;  // lists: supersamples with more fragments than one pixel sorts
  size_t list_max_fragments = 0;  // lists: the most fragments in one supersample
};

class Renderer {
 public:
  // Uploads the model's scans to the GPU of the current context.
  Renderer(gpu::Context& ctx, const TexelModel& model);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders `view` (its intrinsics fix the image size) into an offscreen target and reads it back.
  RenderResult render(const CameraView& view, const RenderOptions& opts);
  // Renders into the currently bound draw framebuffer (the viewer's window), no read-back.
  void draw(const CameraView& view, const RenderOptions& opts, unsigned target_fbo);

  const FrameStats& last_frame() const;
  size_t gpu_bytes(size_t scan) const;  // GPU memory of one scan
  const TexelModel& model() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace texel::render
