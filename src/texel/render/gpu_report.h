#pragma once
// `texel info --gpu`: the GPU memory of each scan once uploaded (textures, triangle lists and
// their a_t, parameters), the totals, the device's limits, and what a frame's targets and the
// passes compositor's per-scan layers take at a view.
#include <string>

#include <nlohmann/json.hpp>

#include "texel/model/texel_image.h"
#include "texel/render/renderer.h"

namespace texel::render {

// The frame whose memory is reported: a view (scan:K / test:K; empty: test:0 when there are test
// views, else scan:0, as `bench`), its size (0: the view's), and render's samples and layer budget.
struct GpuFrame {
  std::string view;
  int width = 0, height = 0;
  int samples = RenderOptions{}.samples;
  double layer_budget_mib = RenderOptions{}.layer_budget_mib;
};

// Uploads the model to a headless context and reports; throws texel::Error when it does not fit
// or when the frame's options are invalid.
nlohmann::json describe_gpu(const TexelModel& model, const GpuFrame& frame = {});
std::string format_gpu_description(const nlohmann::json& j);

}  // namespace texel::render
