// Viewer scripts: parsing and validation.
#include <gtest/gtest.h>

#include <fstream>

#include "support/test_support.h"
#include "texel/core/error.h"
#include "texel/view/view_script.h"

using namespace texel;

TEST(ViewScript, ParsesTimedActions) {
  const auto p = test::temp_dir() / "s.json";
  std::ofstream(p) << R"({"actions": [{"frame": 0, "mode": "best"}, {"time": 0.5, "orbit": [0.1, 0]},
                         {"frame": 3, "screenshot": "a.png"}, {"frame": 4, "quit": true}]})";
  const auto s = view::load_script(p);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].verb, "mode");
  EXPECT_EQ(*s[0].frame, 0);
  EXPECT_DOUBLE_EQ(*s[1].time, 0.5);
  EXPECT_EQ(s[2].value, "a.png");
}

TEST(ViewScript, RejectsBadActionsWithTheirIndex) {
  const auto p = test::temp_dir() / "s.json";
  std::ofstream(p) << R"([{"frame": 0, "mode": "best"}, {"frame": 1, "orbit": 3}])";
  try {
    view::load_script(p);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("action 1"), std::string::npos) << e.what();
  }
  std::ofstream(p) << R"([{"mode": "best"}])";
  EXPECT_THROW(view::load_script(p), Error);  // no time
  std::ofstream(p) << R"([{"frame": 0, "dance": 1}])";
  EXPECT_THROW(view::load_script(p), Error);
  std::ofstream(p) << "null";
  try {
    view::load_script(p);
    FAIL() << "null accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("s.json: a view script is an object {\"actions\": [...]} or an array"),
              std::string::npos)
        << e.what();
  }
}

// Sweep 14 (B1, B3, D13): every value a later frame would trip over is refused up front, naming the
// script: a time that would block the script's end, options and flags of the wrong type, unknown
// modes and options, camera moves that leave every later frame empty.
TEST(ViewScript, RefusesWhatWouldHangOrThrowLater) {
  const auto p = test::temp_dir() / "s.json";
  for (const char* action : {R"({"time": 1e300, "orbit": [0.1, 0]})", R"({"frame": 1099511627776, "quit": true})",
                             R"({"frame": 1, "option": {"beta": "nan"}})", R"({"frame": 1, "option": {"bta": 2}})",
                             R"({"frame": 1, "hide_ui": "yes"})", R"({"frame": 1, "mode": "foo"})",
                             R"({"frame": 1, "compositor": "foo"})", R"({"frame": 1, "fly": [1e300, 0, 0]})",
                             R"({"frame": 1, "fly": ["a", 0, 0]})", R"({"frame": 1, "zoom": -1e300})",
                             R"({"frame": 1, "orbit": [1e308, 0]})", R"({"frame": 1, "option": {"samples": 3}})",
                             R"({"frame": 1, "option": {"beta": -1}})", R"({"frame": 1, "screenshot": "a\u0000b.png"})"}) {
    std::ofstream(p) << "[{\"frame\": 0, \"mode\": \"best\"}, " << action << "]";
    try {
      view::load_script(p);
      ADD_FAILURE() << action << " was accepted";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("s.json"), std::string::npos) << m;
      EXPECT_NE(m.find("action 1"), std::string::npos) << m;
    }
  }
  std::ofstream(p) << R"([{"time": 3600, "quit": true}, {"frame": 2, "option": {"beta": 4, "samples": 1}},
                         {"frame": 3, "hide_ui": true}, {"frame": 4, "fly": [1, 2, 3]}])";
  EXPECT_EQ(view::load_script(p).size(), 4u);
}

// Sweep 16: values that were read loosely. "quit": false quit (any value did), an action with both
// clocks ignored "time", and samples 4.7 became 4.
TEST(ViewScript, QuitIsABooleanAndOneClockAndIntegerSamples) {
  const auto p = test::temp_dir() / "s.json";
  auto refused = [&](const std::string& action, const std::string& why) {
    std::ofstream(p) << "[{\"frame\": 0, \"mode\": \"best\"}, " << action << "]";
    try {
      view::load_script(p);
      ADD_FAILURE() << action << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("s.json: action 1: " + why), std::string::npos) << e.what();
    }
  };
  refused(R"({"frame": 1, "quit": "no"})", "'quit' needs true or false");
  refused(R"({"frame": 1, "quit": 1})", "'quit' needs true or false");
  refused(R"({"frame": 1, "time": 2, "quit": true})", "has both 'frame' and 'time'");
  refused(R"({"frame": 1, "option": {"samples": 4.7}})", "option 'samples' needs an integer (1, 4, 9 or 16), got 4.7");
  std::ofstream(p) << R"([{"frame": 1, "quit": false}, {"frame": 2, "option": {"samples": 4.0}}, {"frame": 3, "quit": true}])";
  const auto s = view::load_script(p);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_FALSE(view::quits(s[0]));
  EXPECT_TRUE(view::quits(s[2]));
}

// Sweep 16: an action that could never run was dropped in silence (a screenshot after a quit, or
// due after --frames ended the run); it is refused, naming the action and its file.
TEST(ViewScript, ActionsThatWouldNeverRunAreRefused) {
  const auto p = test::temp_dir() / "late.json";
  auto schedule_error = [&](const char* json, int frames) -> std::string {
    std::ofstream(p) << json;
    try {
      view::check_schedule(view::load_script(p), p, frames);
      return "";
    } catch (const Error& e) {
      return e.what();
    }
  };
  EXPECT_NE(schedule_error(R"([{"frame": 5, "screenshot": "late.png"}])", 3)
                .find("late.json: action 0 (screenshot late.png) would run at frame 5 or later, after the run ends "
                      "(--frames 3: frames 0..2)"),
            std::string::npos);
  // Order counts: an action waits for the ones before it.
  EXPECT_NE(schedule_error(R"([{"frame": 4, "mode": "best"}, {"frame": 1, "screenshot": "a.png"}])", 4)
                .find("action 0 ('mode') would run at frame 4"),
            std::string::npos);
  EXPECT_NE(schedule_error(R"([{"frame": 3, "quit": true}, {"frame": 4, "screenshot": "a.png"}])", 0)
                .find("action 1 (screenshot a.png) comes after the quit of action 0 and would never run"),
            std::string::npos);
  // Within bounds, unbounded, after a quit that does not quit, or timed (checked as the run goes): fine.
  EXPECT_EQ(schedule_error(R"([{"frame": 2, "screenshot": "a.png"}, {"frame": 2, "quit": true}])", 3), "");
  EXPECT_EQ(schedule_error(R"([{"frame": 50, "screenshot": "a.png"}])", 0), "");
  EXPECT_EQ(schedule_error(R"([{"frame": 1, "quit": false}, {"frame": 2, "screenshot": "a.png"}])", 3), "");
  EXPECT_EQ(schedule_error(R"([{"time": 9, "screenshot": "a.png"}])", 3), "");
}
