#pragma once
// Shared by the bad-input tests: a small valid native dataset in a temp folder that each test
// breaks in one way, and the check every refusal must pass (issue 2, "Bad input").
#include <gtest/gtest.h>

#include <filesystem>
#include <initializer_list>
#include <string>

#include <nlohmann/json.hpp>

#include "support/test_support.h"

namespace texel::test {

// Two 16x12 plane scans "a" and "b" (images/a.png, depth/a.exr, ...) written by
// write_native_dataset; j_ holds its transforms.json for the test to edit.
class BadInput : public ::testing::Test {
 protected:
  void SetUp() override;

  nlohmann::json& frame(size_t i) { return j_["frames"][i]; }
  void write_json() const;                  // j_ -> transforms.json
  void write_text(const std::string& rel, const std::string& text) const;
  std::string read(const std::string& rel) const;
  CmdResult info(const std::string& flags = "") const;

  std::filesystem::path dir_;
  nlohmann::json j_;
};

// A clean refusal: exit code 1 (texel::Error, not a crash or an unexpected exception), one to
// three lines on stderr, the offending file's name and at least one of `words` in them.
void expect_refused(const CmdResult& r, const std::string& file, std::initializer_list<const char*> words);

// Encodes with OpenCV (tests only): ext ".jpg", ".tiff", ".png"; type is an OpenCV Mat type.
std::string encode_with_opencv(const std::string& ext, int w, int h, int cv_type, double value);

}  // namespace texel::test
