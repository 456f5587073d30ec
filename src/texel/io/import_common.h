#pragma once
// Helpers the importers share: strict number parsing with file:line errors, whitespace-separated
// text tables, and the OpenCV -> OpenGL pose conversion with a rigidity check.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "texel/core/camera.h"
#include "texel/core/types.h"

namespace texel::importer {

// The largest |k_i| or |p_i| of an OpenCV distortion model a loader accepts: real lenses stay
// within a few units (fisheyes reach tens); far beyond, the model folds the image over itself.
inline constexpr double kMaxDistortion = 1e3;

// One non-empty, non-comment line of a text file, split on whitespace.
struct TextRow {
  int line = 0;  // 1-based line number in the file
  std::vector<std::string> tokens;
};

// Reads a text file (at most max_bytes) as rows of tokens; '#' starts a comment.
std::vector<TextRow> read_text_rows(const std::filesystem::path& p, size_t max_bytes = size_t(64) << 20);

// A finite number from a token; throws "FILE:LINE: <what>: 'tok' is not a number".
// A token quoted in a message with every byte outside printable ASCII as \xNN: a byte-order mark
// or a binary file's bytes would otherwise be invisible or garble the line.
std::string shown_token(std::string_view tok);

double parse_number(std::string_view tok, const std::filesystem::path& file, int line, std::string_view what);
// The tokens [first, first + n) of a row as numbers; throws when the row is shorter.
std::vector<double> row_numbers(const TextRow& row, size_t first, size_t n, const std::filesystem::path& file,
                                std::string_view what);

// Reads a 4x4 matrix from a text file holding 16 numbers (4 rows of 4, as 7-Scenes poses).
Mat4d read_matrix4_file(const std::filesystem::path& p);

// Checks that a camera-to-world pose is rigid (else throws naming `file` and `what`), removes
// rounding from its rotation, and converts it from OpenCV camera axes (x right, y down, z forward)
// to texel's OpenGL axes: world_from_color = T_opencv * diag(1, -1, -1, 1).
Mat4d opengl_pose_from_opencv(const Mat4d& cam_to_world, const std::filesystem::path& file, std::string_view what);

// The nearest orthonormal rotation (SVD), so poses written and re-read stay bit-stable.
Mat3d orthonormalized(const Mat3d& r);

// OpenCV-convention intrinsics (pixel centres at integers) to texel's (centres at u + 0.5).
Intrinsics from_opencv_intrinsics(double fx, double fy, double cx, double cy, int w, int h);

// A published camera's intrinsics (OpenCV convention, for 640x480 images) for a w x h image: fx and
// cx scaled by w / 640, fy and cy by h / 480 (a sequence stored at another size was resized).
Intrinsics default_intrinsics_640x480(double fx, double fy, double cx, double cy, int w, int h);
// The words a fallback's warning adds: "for 640x480 images" or "scaled from 640x480 to WxH".
std::string default_size_note(int w, int h);

// Files in `dir` with one of the given extensions (lower-case, with dot), sorted by name.
std::vector<std::filesystem::path> list_files(const std::filesystem::path& dir, const std::vector<std::string>& exts);

// The same for every entry, whatever it is (a folder, a broken link, a FIFO): for names that are
// meant to be files, so that reading one names what is wrong rather than the file being skipped.
std::vector<std::filesystem::path> list_entries(const std::filesystem::path& dir, const std::vector<std::string>& exts);

// Whether something is at p, a broken symbolic link included: an optional file (a camera file)
// that is there but cannot be read must give its error, not the defaults of an absent one.
bool present(const std::filesystem::path& p);

}  // namespace texel::importer
