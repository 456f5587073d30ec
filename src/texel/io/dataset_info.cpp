#include "texel/io/dataset_info.h"

#include "texel/core/plural.h"

#include <algorithm>

#include <fmt/format.h>

namespace texel {

using nlohmann::json;

static json vec_json(const Vec3d& v) { return {v.x(), v.y(), v.z()}; }

json describe_model(const TexelModel& model) {
  json j;
  j["format"] = model.source_format;
  j["root"] = model.root.string();
  j["scans"] = json::array();
  for (size_t i = 0; i < model.scans.size(); ++i) {
    const TexelImage& s = model.scans[i];
    std::vector<float> r;
    for (float x : s.range)
      if (is_return(x)) r.push_back(x);
    std::sort(r.begin(), r.end());
    json e;
    e["index"] = i;
    e["name"] = s.name;
    e["depth_model"] = to_string(s.grid.model);
    e["depth_type"] = to_string(s.source_depth_type);
    e["depth_size"] = {s.grid.w, s.grid.h};
    e["color_size"] = {s.color.w, s.color.h};
    e["valid_fraction"] = s.range.empty() ? 0.0 : static_cast<double>(r.size()) / s.range.size();
    if (!r.empty()) e["range"] = {{"min", r.front()}, {"median", r[r.size() / 2]}, {"max", r.back()}};
    else e["range"] = nullptr;
    e["sensor_position"] = vec_json(s.sensor_origin());
    e["color_focal"] = {s.color_intrinsics.fx, s.color_intrinsics.fy};
    e["angular_pitch"] = s.theta;
    e["color_path"] = s.color_path.string();
    e["depth_path"] = s.depth_path.string();
    j["scans"].push_back(e);
  }
  j["test_views"] = json::array();
  for (size_t i = 0; i < model.test_views.size(); ++i) {
    const CameraView& v = model.test_views[i];
    j["test_views"].push_back({{"index", i},
                               {"name", v.name},
                               {"size", {v.intrinsics.w, v.intrinsics.h}},
                               {"position", vec_json(v.world_from_camera.block<3, 1>(0, 3))},
                               {"color_path", v.color_path.string()},
                               {"depth_path", v.depth_path.string()}});
  }
  if (!model.bounds.empty()) j["bounds"] = {{"min", vec_json(model.bounds.lo)}, {"max", vec_json(model.bounds.hi)}};
  else j["bounds"] = nullptr;
  j["r_1"] = model.r_1;
  return j;
}

std::string format_model_description(const json& j) {
  std::string out = fmt::format("dataset {} ({}), {}, {}\n", j["root"].get<std::string>(),
                                j["format"].get<std::string>(), counted(j["scans"].size(), "scan"), counted(j["test_views"].size(), "test view"));
  out += fmt::format("  {:>3}  {:<20} {:<9} {:<5} {:>9} {:>9} {:>6}  {:>24}  {}\n", "#", "name", "model", "type",
                     "depth", "colour", "valid", "range min/med/max (m)", "sensor position");
  for (const auto& s : j["scans"]) {
    std::string range = "no returns";
    if (!s["range"].is_null())
      range = fmt::format("{:.3f}/{:.3f}/{:.3f}", s["range"]["min"].get<double>(), s["range"]["median"].get<double>(),
                          s["range"]["max"].get<double>());
    const auto& p = s["sensor_position"];
    out += fmt::format("  {:>3}  {:<20} {:<9} {:<5} {:>9} {:>9} {:>5.1f}%  {:>24}  ({:.3f}, {:.3f}, {:.3f})\n",
                       s["index"].get<int>(), s["name"].get<std::string>(), s["depth_model"].get<std::string>(),
                       s["depth_type"].get<std::string>(),
                       fmt::format("{}x{}", s["depth_size"][0].get<int>(), s["depth_size"][1].get<int>()),
                       fmt::format("{}x{}", s["color_size"][0].get<int>(), s["color_size"][1].get<int>()),
                       100 * s["valid_fraction"].get<double>(), range, p[0].get<double>(), p[1].get<double>(),
                       p[2].get<double>());
  }
  if (!j["bounds"].is_null()) {
    const auto& lo = j["bounds"]["min"];
    const auto& hi = j["bounds"]["max"];
    out += fmt::format("  bounds ({:.3f}, {:.3f}, {:.3f}) .. ({:.3f}, {:.3f}, {:.3f})\n", lo[0].get<double>(),
                       lo[1].get<double>(), lo[2].get<double>(), hi[0].get<double>(), hi[1].get<double>(),
                       hi[2].get<double>());
  }
  for (const auto& v : j["test_views"]) {
    const auto& p = v["position"];
    out += fmt::format("  test {:>3}  {:<20} {}x{}  at ({:.3f}, {:.3f}, {:.3f})\n", v["index"].get<int>(),
                       v["name"].get<std::string>(), v["size"][0].get<int>(), v["size"][1].get<int>(),
                       p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
  }
  return out;
}

}  // namespace texel
