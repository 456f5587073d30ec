#pragma once
// Image files: colour (8-bit sRGB PNG/JPEG), depth (16-bit PNG/TIFF, float EXR/PFM/TIFF), masks.
// Every loader probes the header first (size limits, truncation) and throws texel::Error
// naming the file.
#include <filesystem>
#include <optional>
#include <string>

#include "texel/core/image.h"
#include "texel/io/image_probe.h"

namespace texel {

// RGB8 (or RGBA8 when keep_alpha and the file has alpha; RGB files get alpha 255).
ImageU8 load_color(const std::filesystem::path& p, bool rgba = false);

struct DepthImage {
  ImageF values;        // raw values times the scale (metres); no return -> 0
  ImageFormat format = ImageFormat::Unknown;
  bool integer = false;  // 16-bit integer source
  // Set when the scale turned every value into an invalid one (the caller reports it once, with
  // the scan or as the dataset's error, rather than a warning here).
  std::string void_reason;
};

// Loads a depth image. `scale`: metres per unit (default 0.001 for 16-bit, 1 for float).
// channels: 1 for z/range, 3 for xyz grids. 8-bit and wrong channel counts are refused.
DepthImage load_depth(const std::filesystem::path& p, std::optional<double> scale, int channels = 1);

// 8-bit mask, non-zero = valid.
ImageU8 load_mask(const std::filesystem::path& p);

// Header only (size checks, no decode).
ImageHeader probe_image_file(const std::filesystem::path& p);
// Header only, plus the rules load_color / load_depth apply to the header (format, bit depth,
// channels): for files that are validated but not decoded (ground-truth views).
ImageHeader probe_color_file(const std::filesystem::path& p);
ImageHeader probe_depth_file(const std::filesystem::path& p, int channels = 1);

// Atomic writers (temp name + rename).
void save_png(const std::filesystem::path& p, const ImageU8& img);
void save_png16(const std::filesystem::path& p, const ImageU16& img);
void save_exr(const std::filesystem::path& p, const ImageF& img);  // 1 or 3 channels, float32
// The bytes those writers write (for outputs committed together: atomic_file.h StagedFile).
std::string encode_png(const ImageU8& img);
std::string encode_exr(const ImageF& img);

// An output colour image in the format its name asks for, by extension (any case): ".png" or none
// (a device, a pipe) -> PNG; ".jpg" / ".jpeg" -> JPEG, quality 95, alpha dropped (uncovered pixels
// keep the background colour); ".bmp"; ".tif" / ".tiff". check_color_output_name throws
// texel::Error naming the file for any other extension, before anything is rendered.
void check_color_output_name(const std::filesystem::path& p);
std::string encode_color_for(const std::filesystem::path& p, const ImageU8& img);
// Whether the image format p's name picks keeps an alpha channel (PNG, TIFF; not JPEG, BMP).
bool color_output_keeps_alpha(const std::filesystem::path& p);

}  // namespace texel
