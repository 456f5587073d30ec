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

// Sweep 26: a line break in a file's name ended the CLI's printed message at it ("nl").
TEST(Error, AFileNamesControlBytesAreShown) {
  try {
    texel::fail("nl\nx/transforms.json", "malformed JSON");
    FAIL() << "fail() returned";
  } catch (const texel::Error& e) {
    EXPECT_EQ(std::string(e.what()), "nl\\x0ax/transforms.json: malformed JSON");
  }
}
