#pragma once
// A viewer script: timed actions for tests and users' scripts (camera moves, mode changes,
// screenshots). JSON: {"actions": [{"frame": 3, "orbit": [0.2, 0]}, {"time": 1.5, "screenshot": "a.png"}, ...]}
// Each action has a time ("frame": N or "time": seconds since start) and one verb:
//   "mode": NAME, "compositor": NAME, "orbit": [dx, dy] (radians), "pan": [dx, dy] (pivot distances),
//   "zoom": STEPS, "fly": [x, y, z] (metres, camera axes), "view": "scan:K" | "test:K" | "home",
//   "screenshot": FILE, "hide_ui": BOOL, "option": {"beta": 4, ...}, "quit": BOOL (false: no quit).
// "frame" counts the viewer's loop passes from 0 (what --frames counts); an action has one of
// "frame" and "time", not both; option "samples" is an integer.
// Actions run strictly in their order in the file: one waits until every earlier one has run,
// so {"time": 100, ...} followed by {"frame": 5, "quit": true} quits after 100 s, not at frame 5.
// A top-level array is the actions alone.
// Every action must get to run, or the viewer fails naming it: an action after a quit, or one at
// frame N or later under --frames N, is refused before the window opens; a time-based action
// still pending when --frames ends the run fails it at the end (exit 1). Closing the window
// first only warns of the screenshots not taken. --screenshot FILE is taken at the run's last
// frame: the quit's, or the last of --frames; with a script, one of the two is required.
// Once every action has run (and no quit), the viewer waits for input as without a script.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "texel/render/renderer.h"

namespace texel::view {

struct ScriptAction {
  std::optional<int> frame;
  std::optional<double> time;
  std::string verb;         // one of the verbs above
  nlohmann::json value;     // its argument
};

// Parses and validates a script file; throws texel::Error naming the file and the action.
std::vector<ScriptAction> load_script(const std::filesystem::path& file);

// Whether the action is a quit that quits ("quit": true).
bool quits(const ScriptAction& a);

// The action for messages: its verb, and a screenshot's file.
std::string describe(const ScriptAction& a);

// Refuses (texel::Error naming `file` and the action) actions that would never run: after a quit,
// or, with frames > 0, at frame `frames` or later (an action runs no earlier than those before it).
void check_schedule(const std::vector<ScriptAction>& script, const std::filesystem::path& file, int frames);

// An "option" action's key and value applied to render options (alpha, beta, gamma, delta, k_tau,
// c_tau, samples); throws texel::Error for an unknown key. load_script checks the result.
void apply_option(render::RenderOptions& ro, const std::string& key, double v);

}  // namespace texel::view
