#pragma once
// Evaluation protocols (DESIGN.md §8): which views are rendered, from which scans, and what
// they are compared with over which pixels.
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "texel/core/image.h"
#include "texel/model/texel_image.h"

namespace texel::eval {

enum class Protocol {
  TestViews,    // the dataset's ground-truth views (transforms_test.json)
  LeaveOneOut,  // scan k's colour camera rendered from the other scans
};
const char* to_string(Protocol p);
std::optional<Protocol> parse_protocol(const std::string& s);
// test-views when the model has test views, else leave-one-out.
Protocol default_protocol(const TexelModel& model);

// One view to render and compare.
struct EvalCase {
  std::string name;              // "test:0 name" or "scan:3 name": unique, file-name safe via case_slug
  CameraView view;               // the camera to render (its intrinsics fix the image size)
  std::vector<int> exclude;      // scans left out (leave-one-out: the scan itself)
  std::filesystem::path gt_path; // absolute path of the ground-truth image
};

// The cases of a protocol, every `every`-th one (0-based: 0, every, 2 every, ...).
// Throws texel::Error when the protocol cannot run on this model (no test views; fewer than
// two scans for leave-one-out) or `every` < 1.
std::vector<EvalCase> make_cases(const TexelModel& model, Protocol protocol, int every);

// The ground truth of a case, composited on black (RGB8), and the mask it is compared over.
struct GroundTruth {
  ImageU8 rgb;   // straight alpha composited on black, 8 bits
  ImageU8 mask;  // 1 channel, 255 = compared
  ImageF z;      // test views with a depth file: z-depth in metres, 0 = none; empty otherwise
};
// test-views: the view's colour image and its foreground (alpha > 127; all pixels without alpha),
// within the view's mask_path where it has one; its depth file as z when it has one.
// leave-one-out: scan k's colour image and the pixels its valid range samples project to.
// Throws texel::Error naming the file when the image does not match the view's size.
GroundTruth load_ground_truth(const TexelModel& model, Protocol protocol, const EvalCase& c);

// The colour pixels scan k saw: each valid sample projected into its colour image marks a
// block the size of one range sample there (the range grid may be coarser than the colour).
ImageU8 scan_footprint_mask(const TexelImage& scan);

// A file-name-safe form of a case name ("test:0 chair/1" -> "test0_chair_1").
std::string case_slug(const std::string& name);

}  // namespace texel::eval
