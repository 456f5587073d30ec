#include "texel/io/image_probe.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>

#include <fmt/format.h>

namespace texel {

const char* to_string(ImageFormat f) {
  switch (f) {
    case ImageFormat::Png: return "PNG";
    case ImageFormat::Jpeg: return "JPEG";
    case ImageFormat::Pfm: return "PFM";
    case ImageFormat::Tiff: return "TIFF";
    case ImageFormat::Exr: return "EXR";
    default: return "unknown";
  }
}

int64_t max_image_pixels() {
  static const int64_t limit = [] {
    if (const char* s = std::getenv("TEXEL_MAX_IMAGE_PIXELS")) {
      const long long v = std::atoll(s);
      if (v > 0) return static_cast<int64_t>(v);
    }
    return static_cast<int64_t>(1) << 28;
  }();
  return limit;
}

namespace {

uint32_t be32(const unsigned char* p) { return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | p[3]; }
uint16_t be16(const unsigned char* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }
uint32_t le32(const unsigned char* p) { return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24); }
uint16_t le16(const unsigned char* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }

bool probe_png(const unsigned char* d, size_t n, ImageHeader& h, std::string& err) {
  if (n < 33) return err = "truncated PNG header", false;
  if (std::memcmp(d + 12, "IHDR", 4) != 0) return err = "PNG without IHDR chunk", false;
  h.w = be32(d + 16);
  h.h = be32(d + 20);
  h.bit_depth = d[24];
  const int color_type = d[25];
  h.channels = color_type == 0 ? 1 : color_type == 2 ? 3 : color_type == 3 ? 3 : color_type == 4 ? 2 : color_type == 6 ? 4 : 0;
  if (h.channels == 0) return err = fmt::format("PNG with invalid colour type {}", color_type), false;
  // Walk the chunks: a complete file ends with IEND.
  size_t off = 8;
  while (off + 12 <= n) {
    const uint32_t len = be32(d + off);
    if (len > n) break;
    if (std::memcmp(d + off + 4, "IEND", 4) == 0) return true;
    off += 12 + static_cast<size_t>(len);
  }
  return err = "truncated PNG (no IEND chunk)", false;
}

bool probe_jpeg(const unsigned char* d, size_t n, ImageHeader& h, std::string& err) {
  size_t off = 2;
  bool found = false;
  while (off + 4 <= n) {
    if (d[off] != 0xFF) { ++off; continue; }
    const unsigned char m = d[off + 1];
    if (m == 0xFF) { ++off; continue; }
    if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) { off += 2; continue; }
    const uint16_t len = be16(d + off + 2);
    if ((m >= 0xC0 && m <= 0xCF) && m != 0xC4 && m != 0xC8 && m != 0xCC) {
      if (off + 10 > n) break;
      h.bit_depth = d[off + 4];
      h.h = be16(d + off + 5);
      h.w = be16(d + off + 7);
      h.channels = d[off + 9];
      found = true;
      break;
    }
    off += 2 + len;
  }
  if (!found) return err = "JPEG without a frame header (truncated or corrupt)", false;
  // A complete JPEG ends with the EOI marker (allow a little trailing padding).
  bool eoi = false;
  for (size_t i = n >= 2 ? n - 2 : 0, k = 0; k < 64 && i > 0; --i, ++k)
    if (d[i] == 0xFF && d[i + 1] == 0xD9) { eoi = true; break; }
  if (!eoi) return err = "truncated JPEG (no end-of-image marker)", false;
  return true;
}

bool probe_pfm(const unsigned char* d, size_t n, ImageHeader& h, std::string& err) {
  // "PF\n" or "Pf\n", then "w h\n", then scale; whitespace-separated.
  std::string head(reinterpret_cast<const char*>(d), std::min<size_t>(n, 256));
  long long w = 0, hh = 0;
  double scale = 0;
  char kind = 0;
  int consumed = 0;
  if (std::sscanf(head.c_str(), "P%c %lld %lld %lf%n", &kind, &w, &hh, &scale, &consumed) != 4)
    return err = "malformed PFM header", false;
  h.channels = kind == 'F' ? 3 : 1;
  h.w = w;
  h.h = hh;
  h.bit_depth = 32;
  h.is_float = true;
  if (w <= 0 || hh <= 0) return err = "PFM with non-positive size", false;
  const size_t header = static_cast<size_t>(consumed) + 1;
  const long double need = static_cast<long double>(w) * hh * h.channels * 4 + header;
  if (need > n) return err = "truncated PFM (fewer pixels than the header says)", false;
  return true;
}

bool probe_tiff(const unsigned char* d, size_t n, ImageHeader& h, std::string& err) {
  const bool le = d[0] == 'I';
  auto r16 = [&](size_t o) { return le ? le16(d + o) : be16(d + o); };
  auto r32 = [&](size_t o) { return le ? le32(d + o) : be32(d + o); };
  if (n < 8) return err = "truncated TIFF header", false;
  const uint32_t ifd = r32(4);
  if (ifd + 2 > n) return err = "truncated TIFF (IFD beyond end of file)", false;
  const uint16_t count = r16(ifd);
  if (ifd + 2 + size_t(count) * 12 > n) return err = "truncated TIFF IFD", false;
  h.channels = 1;
  for (uint16_t i = 0; i < count; ++i) {
    const size_t e = ifd + 2 + size_t(i) * 12;
    const uint16_t tag = r16(e), type = r16(e + 2);
    const uint32_t val = type == 3 ? r16(e + 8) : r32(e + 8);
    if (tag == 256) h.w = val;
    else if (tag == 257) h.h = val;
    else if (tag == 258) h.bit_depth = type == 3 ? static_cast<int>(val) : h.bit_depth;
    else if (tag == 277) h.channels = static_cast<int>(val);
    else if (tag == 339) h.is_float = val == 3;
  }
  if (h.w <= 0 || h.h <= 0) return err = "TIFF without width/height", false;
  return true;
}

bool probe_exr(const unsigned char* d, size_t n, ImageHeader& h, std::string& err) {
  size_t off = 8;
  h.is_float = true;
  h.bit_depth = 32;
  bool have_window = false;
  while (off < n) {
    if (d[off] == 0) return have_window ? true : (err = "EXR without dataWindow", false);
    const size_t name_end = std::find(d + off, d + std::min(n, off + 256), 0) - d;
    if (name_end >= n) break;
    std::string name(reinterpret_cast<const char*>(d + off), name_end - off);
    const size_t type_start = name_end + 1;
    const size_t type_end = std::find(d + type_start, d + std::min(n, type_start + 256), 0) - d;
    if (type_end + 5 > n) break;
    const uint32_t size = le32(d + type_end + 1);
    const size_t val = type_end + 5;
    if (val + size > n) break;
    if (name == "dataWindow" && size >= 16) {
      const auto x0 = static_cast<int32_t>(le32(d + val)), y0 = static_cast<int32_t>(le32(d + val + 4));
      const auto x1 = static_cast<int32_t>(le32(d + val + 8)), y1 = static_cast<int32_t>(le32(d + val + 12));
      h.w = int64_t(x1) - x0 + 1;
      h.h = int64_t(y1) - y0 + 1;
      have_window = true;
    } else if (name == "channels") {
      int c = 0;
      size_t p = val;
      while (p < val + size && d[p] != 0) {
        while (p < val + size && d[p] != 0) ++p;
        p += 1 + 16;
        ++c;
      }
      h.channels = c;
    }
    off = val + size;
  }
  return err = "truncated EXR header", false;
}

}  // namespace

ImageHeader probe_image(std::string_view bytes, std::string& error) {
  ImageHeader h;
  error.clear();
  const auto* d = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t n = bytes.size();
  if (n == 0) return error = "empty file (0 bytes)", h;
  bool ok = false;
  if (n >= 8 && std::memcmp(d, "\x89PNG\r\n\x1a\n", 8) == 0) {
    h.format = ImageFormat::Png;
    ok = probe_png(d, n, h, error);
  } else if (n >= 3 && d[0] == 0xFF && d[1] == 0xD8 && d[2] == 0xFF) {
    h.format = ImageFormat::Jpeg;
    ok = probe_jpeg(d, n, h, error);
  } else if (n >= 3 && d[0] == 'P' && (d[1] == 'F' || d[1] == 'f') && std::isspace(d[2])) {
    h.format = ImageFormat::Pfm;
    ok = probe_pfm(d, n, h, error);
  } else if (n >= 4 && ((d[0] == 'I' && d[1] == 'I' && d[2] == 42 && d[3] == 0) || (d[0] == 'M' && d[1] == 'M' && d[2] == 0 && d[3] == 42))) {
    h.format = ImageFormat::Tiff;
    ok = probe_tiff(d, n, h, error);
  } else if (n >= 4 && le32(d) == 20000630u) {
    h.format = ImageFormat::Exr;
    ok = probe_exr(d, n, h, error);
  } else {
    error = n < 16 ? "truncated or unknown image file" : "unknown image format (expected PNG, JPEG, EXR, PFM or TIFF)";
    return h;
  }
  if (!ok) return h;
  if (h.w <= 0 || h.h <= 0) {
    error = fmt::format("invalid image size {}x{}", h.w, h.h);
  } else if (h.w > 65536 || h.h > 65536 || h.w * h.h > max_image_pixels()) {
    error = fmt::format("image header claims {}x{} pixels, over the limit of {} pixels (TEXEL_MAX_IMAGE_PIXELS)", h.w, h.h,
                        max_image_pixels());
  }
  return h;
}

}  // namespace texel
