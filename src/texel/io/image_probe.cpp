#include "texel/io/image_probe.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <optional>

#include <fmt/format.h>

#include "texel/core/error.h"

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
      char* end = nullptr;
      const double v = std::strtod(s, &end);  // 1e9 as well as 1000000000
      if (end == s || *end || !(v >= 1 && v <= 9e18) || v != std::floor(v))
        throw Error(fmt::format("TEXEL_MAX_IMAGE_PIXELS: '{}' is not a pixel count >= 1", s));
      return static_cast<int64_t>(v);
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
  // Samples per stored pixel (a palette index is one sample) and the channels it decodes to.
  const int samples = color_type == 0 ? 1 : color_type == 2 ? 3 : color_type == 3 ? 1 : color_type == 4 ? 2 : color_type == 6 ? 4 : 0;
  h.channels = color_type == 3 ? 3 : samples;
  if (samples == 0) return err = fmt::format("PNG with invalid colour type {}", color_type), false;
  // Walk the chunks: a complete file ends with IEND.
  size_t off = 8, idat = 0;
  while (off + 12 <= n) {
    const uint32_t len = be32(d + off);
    if (len > n - off - 12) break;
    if (std::memcmp(d + off + 4, "IDAT", 4) == 0) idat += len;
    if (std::memcmp(d + off + 4, "IEND", 4) == 0) {
      // Deflate expands at most ~1032:1, so a header claiming far more pixels than the data can
      // hold is refused here rather than after the decoder has allocated the claimed size.
      const long double raw = static_cast<long double>(h.h) * (1 + (static_cast<long double>(h.w) * samples * h.bit_depth + 7) / 8);
      if (raw > static_cast<long double>(idat) * 1100 + 4096)
        return err = fmt::format("corrupt PNG: {} bytes of image data cannot hold {}x{} pixels", idat, h.w, h.h), false;
      return true;
    }
    off += 12 + static_cast<size_t>(len);
  }
  return err = "truncated PNG (no IEND chunk)", false;
}

bool probe_jpeg(const unsigned char* d, size_t n, ImageHeader& h, std::string& err) {
  size_t off = 2;
  bool found = false, baseline = false;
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
      // Baseline/extended Huffman scans spend at least 2 bits per 8x8 block and component, so
      // a tiny file claiming a huge frame is corrupt (progressive and arithmetic coding can
      // compress further and are left to the decoder).
      baseline = m == 0xC0 || m == 0xC1;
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
  if (baseline && static_cast<long double>(h.w) * h.h > static_cast<long double>(n) * 1024 + 65536)
    return err = fmt::format("corrupt JPEG: {} bytes cannot hold {}x{} pixels", n, h.w, h.h), false;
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
  // The scale's sign is the byte order and its magnitude a factor: 0 or not finite is neither
  // (and OpenCV's decoder would assert on it).
  if (!std::isfinite(scale) || scale == 0) return err = fmt::format("PFM with invalid scale {} (must be finite and not 0)", scale), false;
  const size_t header = static_cast<size_t>(consumed) + 1;
  const long double need = static_cast<long double>(w) * hh * h.channels * 4 + header;
  if (need > n) return err = "truncated PFM (fewer pixels than the header says)", false;
  // A row or more beyond the pixels: the header's size is likely wrong (a taller grid read short).
  if (n - need >= static_cast<long double>(w) * h.channels * 4)
    return err = fmt::format("PFM has {} bytes after the {}x{} pixels its header gives (a wrong size in the header?)",
                             static_cast<long double>(n) - need, w, hh), false;
  return true;
}

bool probe_tiff(const unsigned char* d, size_t n, ImageHeader& h, std::string& err) {
  const bool le = d[0] == 'I';
  auto r16 = [&](size_t o) { return le ? le16(d + o) : be16(d + o); };
  auto r32 = [&](size_t o) { return le ? le32(d + o) : be32(d + o); };
  if (n < 8) return err = "truncated TIFF header", false;
  const size_t ifd = r32(4);
  if (ifd + 2 > n) return err = "truncated TIFF (IFD beyond end of file)", false;
  const uint16_t count = r16(ifd);
  // The IFD's entries are followed by the 4-byte offset of the next IFD (0 for the last).
  if (ifd + 2 + size_t(count) * 12 + 4 > n) return err = "truncated TIFF (IFD cut short)", false;
  // A tag's values: inline when they fit in 4 bytes, else at an offset. SHORT and LONG only
  // (the integer tags read here use nothing else).
  struct Tag {
    size_t at = 0, count = 0;
    int size = 0;  // bytes per value; 0 = absent or unusable type
  };
  auto value = [&](const Tag& t, size_t i) -> uint64_t { return t.size == 2 ? r16(t.at + 2 * i) : r32(t.at + 4 * i); };
  auto tag = [&](size_t e) -> std::optional<Tag> {
    const uint16_t type = r16(e + 2);
    Tag t;
    t.count = r32(e + 4);
    t.size = type == 3 ? 2 : type == 4 ? 4 : 0;
    if (t.size == 0 || t.count == 0) return t;
    const size_t bytes = t.count * static_cast<size_t>(t.size);
    t.at = bytes <= 4 ? e + 8 : r32(e + 8);
    if (t.count > n || t.at + bytes > n) return std::nullopt;
    return t;
  };
  h.channels = 1;
  h.bit_depth = 1;  // the TIFF default
  int compression = 1;
  Tag offsets, counts;
  int64_t tile_w = 0, tile_h = 0;
  for (uint16_t i = 0; i < count; ++i) {
    const size_t e = ifd + 2 + size_t(i) * 12;
    const uint16_t id = r16(e);
    const auto t = tag(e);
    if (!t) return err = fmt::format("truncated TIFF (tag {} beyond end of file)", id), false;
    if (t->size == 0) continue;
    const auto v = static_cast<int64_t>(value(*t, 0));
    if (id == 256) h.w = v;
    else if (id == 257) h.h = v;
    else if (id == 258) h.bit_depth = static_cast<int>(std::min<int64_t>(v, 1024));
    else if (id == 259) compression = static_cast<int>(v);
    else if (id == 277) h.channels = static_cast<int>(std::min<int64_t>(v, 1024));
    else if (id == 339) h.is_float = v == 3;
    else if (id == 273 || id == 324) offsets = *t;
    else if (id == 279 || id == 325) counts = *t;
    else if (id == 322) tile_w = v;
    else if (id == 323) tile_h = v;
  }
  if (h.w <= 0 || h.h <= 0) return err = "TIFF without width/height", false;
  if (tile_w > 65536 || tile_h > 65536 || tile_w * tile_h > max_image_pixels())
    return err = fmt::format("TIFF tiles of {}x{} pixels, over the limit", tile_w, tile_h), false;
  if (offsets.size == 0 || counts.size == 0 || offsets.count != counts.count)
    return err = "corrupt TIFF (no or inconsistent strip/tile offsets)", false;
  long double stored = 0;
  for (size_t i = 0; i < offsets.count; ++i) {
    const uint64_t o = value(offsets, i), c = value(counts, i);
    if (o + c > n) return err = "truncated TIFF (image data beyond end of file)", false;
    stored += c;
  }
  // Uncompressed data must be all there; compressed data cannot beat deflate's ~1032:1.
  const long double raw = static_cast<long double>(h.w) * h.h * h.channels * h.bit_depth / 8;
  if (raw > stored * (compression == 1 ? 1 : 1100) + 4096)
    return err = fmt::format("truncated TIFF ({} bytes of image data for {}x{} pixels)", static_cast<double>(stored), h.w, h.h), false;
  return true;
}

// Scanlines per chunk for each EXR compression method (OpenEXR file layout).
int exr_lines_per_chunk(int compression) {
  switch (compression) {
    case 3: case 5: return 16;           // ZIP, PXR24
    case 4: case 6: case 7: case 8: return 32;  // PIZ, B44, B44A, DWAA
    case 9: return 256;                  // DWAB
    default: return 1;                   // NONE, RLE, ZIPS
  }
}

bool probe_exr(const unsigned char* d, size_t n, ImageHeader& h, std::string& err) {
  if (n < 8) return err = "truncated EXR header", false;
  const uint32_t flags = le32(d + 4);
  if (flags & 0x1800) return err = "multi-part or deep EXR files are not supported", false;
  const bool tiled = flags & 0x200;
  size_t off = 8;
  h.is_float = true;
  h.bit_depth = 32;
  bool have_window = false;
  int compression = 0;
  int64_t tile_w = 0, tile_h = 0;
  int tile_mode = 0;
  while (off < n) {
    if (d[off] == 0) {  // end of header; the chunk offset table follows
      if (!have_window) return err = "EXR without dataWindow", false;
      if (h.w <= 0 || h.h <= 0 || h.w > 65536 || h.h > 65536) return true;  // reported by the caller
      int64_t chunks = 0;
      size_t chunk_header = 8;  // y, data size
      if (!tiled) {
        const int lines = exr_lines_per_chunk(compression);
        chunks = (h.h + lines - 1) / lines;
      } else if (tile_mode == 0 && tile_w > 0 && tile_h > 0) {
        chunks = ((h.w + tile_w - 1) / tile_w) * ((h.h + tile_h - 1) / tile_h);
        chunk_header = 20;  // tile x, y, level x, y, data size
      } else {
        return true;  // mip/rip-mapped tiles: left to the decoder
      }
      const size_t table = off + 1;
      if (table + static_cast<size_t>(chunks) * 8 > n) return err = "truncated EXR (chunk table beyond end of file)", false;
      // An offset or size past the end: the file was cut, or its chunk table is damaged.
      for (int64_t i = 0; i < chunks; ++i) {
        uint64_t o = le32(d + table + 8 * i) | (uint64_t(le32(d + table + 8 * i + 4)) << 32);
        if (o < table || o + chunk_header > n)
          return err = "truncated or damaged EXR (a chunk offset points outside the file)", false;
        const uint32_t size = le32(d + o + chunk_header - 4);
        if (o + chunk_header + size > n)
          return err = "truncated or damaged EXR (a chunk's data runs beyond the end of the file)", false;
      }
      return true;
    }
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
    } else if (name == "compression" && size >= 1) {
      compression = d[val];
    } else if (name == "tiles" && size >= 9) {
      tile_w = le32(d + val);
      tile_h = le32(d + val + 4);
      tile_mode = d[val + 8] & 0x0F;
      if (tile_w > 65536 || tile_h > 65536 || tile_w * tile_h > max_image_pixels())
        return err = fmt::format("EXR tiles of {}x{} pixels, over the limit", tile_w, tile_h), false;
    } else if (name == "channels") {
      int c = 0;
      size_t p = val;
      const size_t first_end = std::find(d + val, d + val + size, 0) - d;
      if (first_end < val + size) {
        h.exr_first_channel.assign(reinterpret_cast<const char*>(d + val), first_end - val);
        h.exr_first_channel_at = val;
      }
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
  // An absurd claimed size is the more useful message even when the file is also truncated.
  if (h.w > 65536 || h.h > 65536 || (h.w > 0 && h.h > 0 && h.w * h.h > max_image_pixels())) {
    error = fmt::format("image header claims {}x{} pixels, over the limit of {} pixels (TEXEL_MAX_IMAGE_PIXELS)", h.w, h.h,
                        max_image_pixels());
  } else if (ok && (h.w <= 0 || h.h <= 0)) {
    error = fmt::format("invalid image size {}x{}", h.w, h.h);
  }
  return h;
}

}  // namespace texel
