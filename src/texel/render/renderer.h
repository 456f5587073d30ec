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
enum class Compositor { Projective, Passes, Lists };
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
  Compositor compositor = Compositor::Projective;  // the faster one
  ReliabilityParams reliability;                // DESIGN.md §4 defaults
  ReliabilityTerm reliability_term = ReliabilityTerm::W;
  int samples = 4;                              // anti-aliasing samples per pixel (1 = off)
  Eigen::Vector3f background = Eigen::Vector3f::Zero();  // sRGB 0..1, alpha 0 where uncovered
  std::vector<int> exclude_scans;               // leave-one-out
  // Screen-adaptive level of detail and top-K scan selection (issue 7): not in this build yet,
  // so lod is off by default; check_options() refuses lod = true and max_scans > 0.
  bool lod = false;
  int max_scans = 0;                            // 0 = all
  float xray_opacity = 0.35f;
};

// Throws texel::Error (one line) for values out of range and for features this build lacks
// (the lists compositor, xray mode, level of detail, max_scans). Renderer::render calls it too.
void check_options(const RenderOptions& opts);

struct RenderResult {
  ImageU8 rgba;        // straight alpha, sRGB, row 0 at the top
  ImageF depth;        // z-depth (metres along the view axis), 0 where uncovered
  double gpu_ms = 0;   // wall time of the frame, glFinish fenced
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

  size_t gpu_bytes(size_t scan) const;  // GPU memory of one scan
  const TexelModel& model() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace texel::render
