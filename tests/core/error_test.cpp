// texel::Error's message is a C string (what()): a NUL quoted from a binary input must not cut it
// short, and its line breaks stay for the CLI, which prints the first line.
#include <gtest/gtest.h>

#include <string>

#include "texel/core/error.h"

TEST(Error, KeepsWhatFollowsANul) {
  const texel::Error e(std::string("pose.txt: '\xff") + '\0' + "\x01' is not a number");
  EXPECT_EQ(std::string(e.what()), "pose.txt: '\xff\\x00\x01' is not a number");
  EXPECT_EQ(std::string(texel::Error("first line\nsecond").what()), "first line\nsecond");
}
