#pragma once
// A summary of a loaded model, for `texel info` (text and --json).
#include <nlohmann/json.hpp>

#include "texel/model/texel_image.h"

namespace texel {

// {format, root, scans: [...], test_views: [...], bounds, r_1}
nlohmann::json describe_model(const TexelModel& model);
std::string format_model_description(const nlohmann::json& info);

}  // namespace texel
