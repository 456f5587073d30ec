#include "texel/view/view_script.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>

#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/io/atomic_file.h"
#include "texel/io/image_io.h"
#include "texel/io/json_parse.h"
#include "texel/render/renderer.h"

namespace texel::view {

using nlohmann::json;

void apply_option(render::RenderOptions& ro, const std::string& key, double v) {
  auto& p = ro.reliability;
  if (key == "alpha") p.alpha = v;
  else if (key == "beta") p.beta = v;
  else if (key == "gamma") p.gamma = v;
  else if (key == "delta") p.delta = v;
  else if (key == "k_tau") p.k_tau = v;
  else if (key == "c_tau") p.c_tau = v;
  else if (key == "samples") ro.samples = v >= 1 && v <= 16 ? static_cast<int>(v) : -1;  // check_options refuses -1
  else throw Error("script option '" + key + "' is not known (alpha, beta, gamma, delta, k_tau, c_tau, samples)");
}

std::vector<ScriptAction> load_script(const std::filesystem::path& file) {
  const json j = parse_json_text(read_file(file, size_t(16) << 20), file);
  const json* list = &j;
  if (!j.is_object() && !j.is_array()) fail(file, "a view script is an object {\"actions\": [...]} or an array of actions");
  if (j.is_object()) {
    if (!j.contains("actions")) fail(file, "missing 'actions'");
    list = &j["actions"];
  }
  if (!list->is_array()) fail(file, "'actions' must be an array");
  if (list->empty()) spdlog::warn("{}: the script has no actions", file.string());
  static const std::set<std::string> verbs = {"mode", "compositor", "orbit", "pan", "zoom", "fly", "view",
                                              "screenshot", "hide_ui", "option", "quit"};
  std::vector<ScriptAction> out;
  for (size_t i = 0; i < list->size(); ++i) {
    const json& a = (*list)[i];
    auto bad = [&](const std::string& m) { fail(file, fmt::format("action {}: {}", i, m)); };
    if (!a.is_object()) bad("must be an object");
    ScriptAction act;
    // Bounded, so that a script always ends: a later action waits for an earlier one.
    constexpr int64_t kMaxFrame = 10'000'000;
    constexpr double kMaxTime = 3600;
    if (a.contains("frame")) {
      if (!a["frame"].is_number_integer() || a["frame"].get<int64_t>() < 0 || a["frame"].get<int64_t>() > kMaxFrame)
        bad(fmt::format("'frame' must be an integer in 0..{}", kMaxFrame));
      act.frame = static_cast<int>(a["frame"].get<int64_t>());
    }
    if (a.contains("time")) {
      if (!a["time"].is_number() || !(a["time"].get<double>() >= 0 && a["time"].get<double>() <= kMaxTime))
        bad(fmt::format("'time' must be a number of seconds in [0, {}]", kMaxTime));
      act.time = a["time"].get<double>();
    }
    if (!act.frame && !act.time) bad("needs 'frame' or 'time'");
    // One clock per action: with both, one of them would be ignored.
    if (act.frame && act.time) bad("has both 'frame' and 'time': give one");
    for (auto it = a.begin(); it != a.end(); ++it) {
      if (it.key() == "frame" || it.key() == "time") continue;
      if (!verbs.count(it.key())) bad("unknown action '" + it.key() + "'");
      if (!act.verb.empty()) bad("more than one verb");
      act.verb = it.key();
      act.value = it.value();
    }
    if (act.verb.empty()) bad("no verb");
    const json& v = act.value;
    // Camera moves: finite and within reason (1e6 radians or metres), or every later frame is empty.
    auto numbers = [](const json& x, size_t n) {
      if (!x.is_array() || x.size() != n) return false;
      for (const json& e : x)
        if (!e.is_number() || !(std::abs(e.get<double>()) <= 1e6)) return false;
      return true;
    };
    if ((act.verb == "orbit" || act.verb == "pan") && !numbers(v, 2))
      bad("'" + act.verb + "' needs [dx, dy], numbers within +-1e6");
    if (act.verb == "fly" && !numbers(v, 3)) bad("'fly' needs [x, y, z], numbers within +-1e6");
    if (act.verb == "zoom" && !numbers(json::array({v}), 1)) bad("'zoom' needs a number within +-1e6");
    if ((act.verb == "mode" || act.verb == "compositor" || act.verb == "view" || act.verb == "screenshot") &&
        !v.is_string())
      bad("'" + act.verb + "' needs a string");
    if (act.verb == "mode" && !render::parse_mode(v.get<std::string>()))
      bad("unknown mode '" + v.get<std::string>() + "'");
    if (act.verb == "compositor" && !render::parse_compositor(v.get<std::string>()))
      bad("unknown compositor '" + v.get<std::string>() + "'");
    if (act.verb == "hide_ui" && !v.is_boolean()) bad("'hide_ui' needs true or false");
    if (act.verb == "quit" && !v.is_boolean()) bad("'quit' needs true or false");
    if (act.verb == "option") {
      if (!v.is_object()) bad("'option' needs an object");
      // Applied to default options and checked as the renderer will, so a bad value fails here.
      render::RenderOptions ro;
      for (auto it = v.begin(); it != v.end(); ++it) {
        if (!it.value().is_number() || !std::isfinite(it.value().get<double>()))
          bad(fmt::format("option '{}' needs a finite number", it.key()));
        // A count is not rounded: 4.7 samples is a mistake, not 4.
        if (it.key() == "samples" && it.value().get<double>() != std::floor(it.value().get<double>()))
          bad(fmt::format("option 'samples' needs an integer (1, 4, 9 or 16), got {}", it.value().dump()));
        try {
          apply_option(ro, it.key(), it.value().get<double>());
          render::check_options(ro);
        } catch (const Error& e) {
          bad(fmt::format("option '{}': {}", it.key(), e.what()));
        }
      }
    }
    if (act.verb == "screenshot") {  // a bad path fails before the window opens, not at that frame
      // The file system would cut the name at a NUL and write another file.
      if (v.get<std::string>().find('\0') != std::string::npos) bad("'screenshot' holds a NUL character (\\u0000)");
      check_output_file(v.get<std::string>());
      check_color_output_name(v.get<std::string>());
    }
    out.push_back(std::move(act));
  }
  return out;
}

std::string describe(const ScriptAction& a) {
  if (a.verb == "screenshot") return "screenshot " + a.value.get<std::string>();
  return "'" + a.verb + "'";
}

bool quits(const ScriptAction& a) { return a.verb == "quit" && a.value.is_boolean() && a.value.get<bool>(); }

void check_schedule(const std::vector<ScriptAction>& script, const std::filesystem::path& file, int frames) {
  std::optional<size_t> quit;
  int earliest = 0;  // an action runs no earlier than any action before it
  for (size_t i = 0; i < script.size(); ++i) {
    const ScriptAction& a = script[i];
    if (quit)
      fail(file, fmt::format("action {} ({}) comes after the quit of action {} and would never run", i, describe(a), *quit));
    if (a.frame) earliest = std::max(earliest, *a.frame);
    if (frames > 0 && earliest >= frames)
      fail(file, fmt::format("action {} ({}) would run at frame {} or later, after the run ends (--frames {}: "
                             "frames 0..{})",
                             i, describe(a), earliest, frames, frames - 1));
    if (quits(a)) quit = i;
  }
}

}  // namespace texel::view
