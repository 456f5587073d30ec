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
