#include "texel/view/view_script.h"

#include <set>

#include "texel/core/error.h"
#include "texel/io/atomic_file.h"
#include "texel/io/image_io.h"
#include "texel/io/json_parse.h"

namespace texel::view {

using nlohmann::json;

std::vector<ScriptAction> load_script(const std::filesystem::path& file) {
  const json j = parse_json_text(read_file(file, size_t(16) << 20), file);
  const json* list = &j;
  if (j.is_object()) {
    if (!j.contains("actions")) fail(file, "missing 'actions'");
    list = &j["actions"];
  }
  if (!list->is_array()) fail(file, "'actions' must be an array");
  static const std::set<std::string> verbs = {"mode", "compositor", "orbit", "pan", "zoom", "fly", "view",
                                              "screenshot", "hide_ui", "option", "quit"};
  std::vector<ScriptAction> out;
  for (size_t i = 0; i < list->size(); ++i) {
    const json& a = (*list)[i];
    auto bad = [&](const std::string& m) { fail(file, fmt::format("action {}: {}", i, m)); };
    if (!a.is_object()) bad("must be an object");
    ScriptAction act;
    if (a.contains("frame")) {
      if (!a["frame"].is_number_integer() || a["frame"].get<int>() < 0) bad("'frame' must be an integer >= 0");
      act.frame = a["frame"].get<int>();
    }
    if (a.contains("time")) {
      if (!a["time"].is_number() || a["time"].get<double>() < 0) bad("'time' must be a number >= 0");
      act.time = a["time"].get<double>();
    }
    if (!act.frame && !act.time) bad("needs 'frame' or 'time'");
    for (auto it = a.begin(); it != a.end(); ++it) {
      if (it.key() == "frame" || it.key() == "time") continue;
      if (!verbs.count(it.key())) bad("unknown action '" + it.key() + "'");
      if (!act.verb.empty()) bad("more than one verb");
      act.verb = it.key();
      act.value = it.value();
    }
    if (act.verb.empty()) bad("no verb");
    const json& v = act.value;
    const bool pair = v.is_array() && v.size() == 2 && v[0].is_number() && v[1].is_number();
    if ((act.verb == "orbit" || act.verb == "pan") && !pair) bad("'" + act.verb + "' needs [dx, dy]");
    if (act.verb == "fly" && !(v.is_array() && v.size() == 3)) bad("'fly' needs [x, y, z]");
    if (act.verb == "zoom" && !v.is_number()) bad("'zoom' needs a number");
    if ((act.verb == "mode" || act.verb == "compositor" || act.verb == "view" || act.verb == "screenshot") &&
        !v.is_string())
      bad("'" + act.verb + "' needs a string");
    if (act.verb == "option" && !v.is_object()) bad("'option' needs an object");
    if (act.verb == "screenshot") {  // a bad path fails before the window opens, not at that frame
      check_output_file(v.get<std::string>());
      check_color_output_name(v.get<std::string>());
    }
    out.push_back(std::move(act));
  }
  return out;
}

}  // namespace texel::view
