#pragma once
// Reads an image file's header without decoding it, so that sizes are checked before any
// allocation and truncated files are refused before a codec sees them.
#include <cstdint>
#include <string>
#include <string_view>

namespace texel {

enum class ImageFormat { Unknown, Png, Jpeg, Pfm, Tiff, Exr };

struct ImageHeader {
  ImageFormat format = ImageFormat::Unknown;
  int64_t w = 0, h = 0;
  int channels = 0;   // 0 when the header does not say (EXR: counted channels)
  int bit_depth = 0;  // per channel; 32 for float formats
  bool is_float = false;
  std::string exr_first_channel;   // EXR: the first channel's name (channels are sorted by name)
  size_t exr_first_channel_at = 0;  // and its offset in the file
};

const char* to_string(ImageFormat f);

// Parses the header; returns an error message (empty on success) in `error`.
ImageHeader probe_image(std::string_view bytes, std::string& error);

// Largest pixel count texel decodes (configurable with TEXEL_MAX_IMAGE_PIXELS).
int64_t max_image_pixels();

}  // namespace texel
