#pragma once
// `texel demo`: the loop in one command. Synthesises the built-in room (noisy ladar + camera),
// renders every mode at a held-out view, measures each against the ground truth and writes a
// labelled side-by-side PNG with the PSNR per mode.
#include <filesystem>
#include <string>

#include "texel/eval/evaluate.h"

namespace texel::eval {

struct DemoResult {
  std::filesystem::path scene, report, picture;  // the dataset, report.md, the side-by-side PNG
  size_t scans = 0;
  EvalReport eval;
};

// Writes DIR/scene (the dataset), DIR/eval (the report) and DIR/demo.png, together atomically.
// seed: the synthesis seed.
DemoResult run_demo(const std::filesystem::path& dir, uint64_t seed = 1);

// The small table printed by `texel demo`: PSNR / SSIM / coverage per mode.
std::string demo_table(const EvalReport& r);

}  // namespace texel::eval
