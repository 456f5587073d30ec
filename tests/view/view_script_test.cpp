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
}
