#include "texel/render/fragment_lists.h"

#include <algorithm>
#include <cstdint>
#include <string>

#include <fmt/format.h>

#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/gpu/limits.h"

namespace texel::render {

namespace {

constexpr double kMiB = 1024.0 * 1024.0;

// The need in as many decimals (2 to 6) as it takes to read above the budget (1.16 MiB over 1, not
// 1 over 1); the budget as given.
std::string over_budget(size_t nodes, double budget_mib) {
  const double need_mib = static_cast<double>(nodes) * kListNodeBytes / kMiB;
  int decimals = 2;
  while (decimals < 6 && std::stod(fmt::format("{:.{}f}", need_mib, decimals)) <= budget_mib) ++decimals;
  return fmt::format("fragment lists need {} nodes ({:.{}f} MiB) for this view, over the list budget of {} MiB (raise "
                     "--list-budget, lower --samples or the image size, or use --max-scans)",
                     nodes, need_mib, decimals, budget_mib);
}

class ListsCompositor final : public CompositorPass {
 public:
  void accumulate(const Frame& f) override {
    const int sw = f.targets.w * f.targets.ss, sh = f.targets.h * f.targets.ss;
    ensure_heads(sw, sh);
    const gpu::Limits limits = gpu::query_limits();
    // First guess: four fragments per supersample (or the last frame's need), within the budget:
    // an error names what a frame needed, counted, never a guess.
    const double budget_mib = f.opts.list_budget_mib;
    const auto budget_nodes = static_cast<size_t>(budget_mib * kMiB / kListNodeBytes);
    size_t wanted = std::min(std::max(capacity_, static_cast<size_t>(sw) * sh * 4), budget_nodes);
    int retries = 0;
    for (;;) {
      ensure_nodes(wanted, budget_mib, limits);
      const uint32_t count = build(f);
      if (count <= capacity_) {
        f.stats->list_nodes = count;
        break;
      }
      if (count > budget_nodes)
        throw DoesNotFit(over_budget(count, budget_mib));
      // Too small: grow to what the frame needed (plus room for a moving camera) and draw again.
      if (++retries > 2) throw InternalError(fmt::format("fragment lists still overflow after growing to {} nodes", capacity_));
      wanted = std::min(static_cast<size_t>(count) + count / 4, budget_nodes);
      spdlog::debug("fragment lists: {} nodes needed, {} held; growing", count, capacity_);
    }
    f.stats->list_capacity = capacity_;
    f.stats->list_bytes = capacity_ * kListNodeBytes + static_cast<size_t>(sw) * sh * 4;
    f.stats->list_retries = retries;
    sort_and_composite(f, sw, sh);
  }

 private:
  gpu::Texture heads_;
  int heads_w_ = 0, heads_h_ = 0;
  gpu::Buffer nodes_, links_, counter_, list_stats_;
  gpu::Texture nodes_tex_, links_tex_;  // the node buffers as image buffers
  size_t capacity_ = 0;
  uint32_t warned_truncated_ = 0;  // warn once per change, not every frame of a bench or the viewer

  void ensure_heads(int w, int h) {
    if (w == heads_w_ && h == heads_h_) return;
    heads_ = gpu::make_texture(GL_TEXTURE_2D);
    glTextureStorage2D(heads_.id(), 1, GL_R32UI, w, h);
    heads_w_ = w;
    heads_h_ = h;
    counter_ = gpu::make_buffer();
    glNamedBufferStorage(counter_.id(), sizeof(uint32_t), nullptr, GL_DYNAMIC_STORAGE_BIT);
    list_stats_ = gpu::make_buffer();
    glNamedBufferStorage(list_stats_.id(), 2 * sizeof(uint32_t), nullptr, GL_DYNAMIC_STORAGE_BIT);
    gpu::check_gl("allocating fragment list heads");
  }

  void ensure_nodes(size_t wanted, double budget_mib, const gpu::Limits& limits) {
    if (wanted <= capacity_) return;
    const double need_mib = static_cast<double>(wanted) * kListNodeBytes / kMiB;
    if (need_mib > budget_mib)
      throw DoesNotFit(over_budget(wanted, budget_mib));
    if (static_cast<int64_t>(wanted) > limits.max_texture_buffer_texels || wanted >= 0xffffffffu)
      throw DoesNotFit(fmt::format("fragment lists need {} nodes, over the GPU's buffer texture limit of {} texels (lower "
                              "--samples or the image size, or use --max-scans)",
                              wanted, limits.max_texture_buffer_texels));
    gpu::check_fits(static_cast<int64_t>(wanted * kListNodeBytes), "the fragment lists");
    nodes_ = gpu::make_buffer();
    links_ = gpu::make_buffer();
    glNamedBufferStorage(nodes_.id(), static_cast<GLsizeiptr>(wanted * 16), nullptr, 0);
    glNamedBufferStorage(links_.id(), static_cast<GLsizeiptr>(wanted * 8), nullptr, 0);
    nodes_tex_ = gpu::make_texture(GL_TEXTURE_BUFFER);
    glTextureBuffer(nodes_tex_.id(), GL_RGBA32UI, nodes_.id());
    links_tex_ = gpu::make_texture(GL_TEXTURE_BUFFER);
    glTextureBuffer(links_tex_.id(), GL_RG32UI, links_.id());
    gpu::check_gl("allocating fragment lists");
    capacity_ = wanted;
  }

  void bind(GLuint capacity_uniform_program) const {
    glBindBufferBase(GL_ATOMIC_COUNTER_BUFFER, 0, counter_.id());
    glBindImageTexture(1, nodes_tex_.id(), 0, GL_FALSE, 0, GL_READ_WRITE, GL_RGBA32UI);
    glBindImageTexture(2, links_tex_.id(), 0, GL_FALSE, 0, GL_READ_WRITE, GL_RG32UI);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, list_stats_.id());
    glBindImageTexture(0, heads_.id(), 0, GL_FALSE, 0, GL_READ_WRITE, GL_R32UI);
    glProgramUniform1ui(capacity_uniform_program, glGetUniformLocation(capacity_uniform_program, "u_capacity"),
                        static_cast<GLuint>(capacity_));
  }

  // Every fragment into the lists; returns how many nodes the frame asked for.
  uint32_t build(const Frame& f) {
    const uint32_t end = 0xffffffffu, zero = 0;
    glClearTexImage(heads_.id(), 0, GL_RED_INTEGER, GL_UNSIGNED_INT, &end);
    glNamedBufferSubData(counter_.id(), 0, sizeof zero, &zero);
    const uint32_t stats[2] = {0, 0};
    glNamedBufferSubData(list_stats_.id(), 0, sizeof stats, stats);
    bind(scan_program(f.shaders, "PASS_LIST", {"A_T_ONE 1"}).id());  // both variants (draw_group_a_t)
    bind(scan_program(f.shaders, "PASS_LIST").id());
    GLboolean mask[4];
    glGetBooleanv(GL_COLOR_WRITEMASK, mask);
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    GLboolean depth_test = glIsEnabled(GL_DEPTH_TEST);
    glDisable(GL_DEPTH_TEST);
    for (const GroupDraw& d : f.draws) draw_group_a_t(f, "PASS_LIST", {}, d);
    glColorMask(mask[0], mask[1], mask[2], mask[3]);
    if (depth_test) glEnable(GL_DEPTH_TEST);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_SHADER_IMAGE_ACCESS_BARRIER_BIT | GL_ATOMIC_COUNTER_BARRIER_BIT |
                    GL_BUFFER_UPDATE_BARRIER_BIT);
    uint32_t count = 0;
    glGetNamedBufferSubData(counter_.id(), 0, sizeof count, &count);
    gpu::check_gl("building fragment lists");
    return count;
  }

  void sort_and_composite(const Frame& f, int sw, int sh) {
    std::vector<std::string> defines{fmt::format("LIST_MAX {}", kListMax)};
    if (f.opts.mode == Mode::Xray) {
      defines.push_back("XRAY");
      if (f.opts.xray_complexity) defines.push_back("XRAY_COMPLEXITY");
    } else {
      defines.push_back(f.opts.mode == Mode::Best ? "BEST" : "BLEND");
    }
    const gpu::Program& p = f.shaders.get({"fullscreen.vert.glsl", "lists.frag.glsl"}, defines);
    bind(p.id());
    p.use();
    glUniform2f(glGetUniformLocation(p.id(), "u_target_size"), static_cast<float>(sw), static_cast<float>(sh));
    glUniform1f(glGetUniformLocation(p.id(), "u_xray_opacity"), f.opts.xray_opacity);
    // Xray's depth is its nearest fragment's, back-facing ones included (the front pass culls
    // them): the pass writes it into g0, which the resolve reads, so depth 0 is exactly alpha 0.
    const bool xray = f.opts.mode == Mode::Xray;
    if (xray) glBindImageTexture(3, f.targets.g0.id(), 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA32F);
    // Every group's textures are needed by one pass: bind each group's in turn is impossible, so
    // the sort reads only what the nodes hold plus per-scan parameters (no scan textures).
    glBindVertexArray(f.vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT | (xray ? GL_TEXTURE_FETCH_BARRIER_BIT : 0));
    if (xray) glBindImageTexture(3, 0, 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA32F);
    uint32_t stats[2] = {0, 0};
    glGetNamedBufferSubData(list_stats_.id(), 0, sizeof stats, stats);
    f.stats->pixels_truncated = stats[0];
    f.stats->list_max_fragments = stats[1];
    if (stats[0] > 0 && stats[0] != warned_truncated_)
      spdlog::warn("fragment lists: {} supersamples hold more than {} fragments; their farthest are not ranked",
                   stats[0], kListMax);
    warned_truncated_ = stats[0];
    gpu::check_gl("sorting fragment lists");
  }
};

}  // namespace

std::unique_ptr<CompositorPass> make_lists_compositor() { return std::make_unique<ListsCompositor>(); }

}  // namespace texel::render
