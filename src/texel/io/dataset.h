#pragma once
// Loading any supported dataset (native transforms.json or an importer's source layout,
// auto-detected from the folder) and writing the native format.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "texel/model/texel_image.h"

namespace texel {

struct LoadOptions {
  bool load_test_views = true;                      // read transforms_test.json when present
  std::optional<std::filesystem::path> trajectory;  // Redwood: which .log (default trajectory.log)
};

// One importer: a name, a detector for a folder, and the loader.
struct Importer {
  std::string name;
  bool (*detect)(const std::filesystem::path& dir);
  TexelModel (*load)(const std::filesystem::path& dir, const LoadOptions& opts);
};
const std::vector<Importer>& importers();

// The name of the format found at `path` ("native", "redwood", ...); throws when none fits.
std::string detect_format(const std::filesystem::path& path);

// Loads a dataset folder (or a transforms*.json file), validating every file it names.
TexelModel load_dataset(const std::filesystem::path& path, const LoadOptions& opts = {});

// Refuses (texel::Error naming `out` and `option`) a file output that would replace a file the
// model was read from: a scan's colour, depth or mask, a test view's images, or a metadata file
// of its layout at the top of its folder (transforms.json, a trajectory, pose lists, a .conf).
// Commands that read a dataset and write single files call it before writing.
void check_output_not_input(const TexelModel& model, const std::filesystem::path& out, const std::string& option);
void check_outputs_not_input(const TexelModel& model, const std::vector<std::filesystem::path>& outs,
                             const std::string& option);
// The same for an output folder, which is replaced whole: refuses one that holds any of those files
// (a dataset whose images lie in an earlier output folder, by ../ or absolute paths).
// check_output_folder's guard sees only the input's own folder, before the load.
void check_output_folder_not_input(const TexelModel& model, const std::filesystem::path& out);

// Writes a native dataset into `out` (atomically: a temporary folder renamed into place).
// Depth is float32 EXR in the scan's source depth type (xyz: 3-channel), colour PNG;
// test views' ground-truth files are copied. `before_commit` (may be empty) runs once the folder
// is complete and before it is put in place: a throw there leaves nothing.
void write_native_dataset(const TexelModel& model, const std::filesystem::path& out,
                          const std::function<void()>& before_commit = {});

// `texel synth`'s true_poses.json as parsed JSON, checked to name `model`'s scans in order (one frame
// per scan, file_path stem = scan name). Throws std::exception with the reason otherwise.
nlohmann::json load_true_poses(const std::filesystem::path& file, const TexelModel& model);
// Its frames' transform_matrix_true, checked as a frame's transform_matrix is (texel::Error naming
// the file and the frame).
std::vector<Mat4d> load_true_pose_matrices(const std::filesystem::path& file, const TexelModel& model);

// Native format (transforms.json).
bool detect_native(const std::filesystem::path& dir);
TexelModel load_native(const std::filesystem::path& path, const LoadOptions& opts);

// Shared by importers: a scan from a colour file, a depth image in metres, a pose.
// Fills a pinhole scan whose depth is z (DepthType::Z) or range.
void fill_pinhole_scan(TexelImage& scan, const ImageF& depth_m, DepthType type, const Intrinsics& depth_k);

// The depth camera of a scan whose depth image is co-axial with its colour image (registered to
// it; FORMAT.md without depth_intrinsics): the colour camera scaled to depth_w x depth_h, without
// the lens distortion. A depth image of another shape is more likely a cropped or padded one than
// an unevenly scaled view of the same field: warned about, naming scan.depth_path, while *warned
// is false (then set), so a sequence says it once.
Intrinsics coaxial_depth_intrinsics(const TexelImage& scan, int depth_w, int depth_h, bool* warned = nullptr);

// A camera view from a JSON file holding one frame object of the dataset format
// (`transform_matrix` plus the intrinsics keys: fl_x / camera_angle_x, w, h, cx, cy, ...).
// Its size w x h comes from 'w' and 'h'; else from the image `file_path` names (relative to the
// camera file; opened only then); else, when the file gives neither 'w' nor 'h', from
// `width` x `height` (the render size, 0 = not given), camera_angle_x then spanning that width.
CameraView load_camera_json(const std::filesystem::path& file, int width = 0, int height = 0);

}  // namespace texel
