#pragma once
// `texel info --gpu`: the GPU memory of each scan once uploaded (textures, triangle lists and
// their a_t, parameters), the totals, and the device's limits.
#include <string>

#include <nlohmann/json.hpp>

#include "texel/model/texel_image.h"

namespace texel::render {

// Uploads the model to a headless context and reports; throws texel::Error when it does not fit.
nlohmann::json describe_gpu(const TexelModel& model);
std::string format_gpu_description(const nlohmann::json& j);

}  // namespace texel::render
