#include "texel/io/image_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <limits>
#include <mutex>
#include <new>
#include <vector>

#include <jpeglib.h>  // after <cstdio>: it uses FILE
#include <jerror.h>
#include <png.h>

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <spdlog/spdlog.h>

#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/core/lower_case.h"
#include "texel/io/atomic_file.h"
#include "texel/model/texel_image.h"

namespace fs = std::filesystem;

namespace texel {

namespace {

// OpenCV reads these once, on first use.
void configure_opencv() {
  static std::once_flag once;
  std::call_once(once, [] {
    setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
    setenv("OPENCV_IO_MAX_IMAGE_PIXELS", std::to_string(max_image_pixels()).c_str(), 0);
    // A corrupt file is reported once, by us, naming the file; OpenCV's own warnings (and the
    // codec messages it forwards) would add unnamed lines to stderr.
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  });
}

// cv::imdecode writes "imdecode_(...): can't read header: ..." to std::cerr itself, past its
// logger, for a header its decoder throws on (an EXR with an unknown pixel type); our error names
// the file instead. std::cerr is silenced while any thread decodes; the first in and the last out
// swap its buffer, so concurrent loads cannot leave it silenced.
class QuietCerr {
 public:
  QuietCerr() {
    std::lock_guard<std::mutex> lock(mutex());
    if (depth()++ == 0) saved() = std::cerr.rdbuf(nullptr);
  }
  ~QuietCerr() {
    std::lock_guard<std::mutex> lock(mutex());
    if (--depth() == 0) {
      std::cerr.rdbuf(saved());
      std::cerr.clear();  // a write into the null buffer set badbit
    }
  }
  QuietCerr(const QuietCerr&) = delete;
  QuietCerr& operator=(const QuietCerr&) = delete;

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static int& depth() {
    static int d = 0;
    return d;
  }
  static std::streambuf*& saved() {
    static std::streambuf* b = nullptr;
    return b;
  }
};

struct Loaded {
  std::string bytes;
  ImageHeader header;
};

Loaded read_and_probe(const fs::path& p) {
  configure_opencv();
  Loaded l;
  l.bytes = read_file(p, static_cast<size_t>(std::numeric_limits<int>::max()));  // cv::Mat sizes are int
  std::string err;
  l.header = probe_image(l.bytes, err);
  if (!err.empty()) fail(p, err);
  return l;
}

// PNG and JPEG are decoded through libpng and libjpeg directly, with error handlers of our own:
// OpenCV's decoders leave the libraries' default handlers, which print "libpng error: ..." and
// "Corrupt JPEG data: ..." on stderr, and a JPEG whose data is cut short decodes (grey) with
// only that warning. The transforms are OpenCV's (grfmt_png.cpp, grfmt_jpeg.cpp, OpenCV 4.6),
// so the pixels are the same as cv::imdecode's. flags: cv::IMREAD_UNCHANGED or IMREAD_GRAYSCALE.

struct PngSource {
  const unsigned char* data;
  size_t size, pos;
  std::string error;
  std::vector<png_bytep> rows;
};

void png_on_error(png_structp png, png_const_charp msg) {
  static_cast<PngSource*>(png_get_error_ptr(png))->error = msg;
  png_longjmp(png, 1);
}

void png_on_warning(png_structp, png_const_charp msg) { spdlog::debug("libpng warning: {}", msg); }

void png_read_memory(png_structp png, png_bytep out, size_t n) {
  auto* src = static_cast<PngSource*>(png_get_io_ptr(png));
  if (n > src->size - src->pos) png_error(png, "unexpected end of file");
  std::memcpy(out, src->data + src->pos, n);
  src->pos += n;
}

// Between setjmp and a longjmp only plain locals live here; the image and the row pointers are
// the caller's.
bool png_decode_into(png_structp png, png_infop info, PngSource& src, cv::Mat& out, int flags) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_read_fn(png, &src, png_read_memory);
  png_read_info(png, info);
  png_uint_32 w = 0, h = 0;
  int bit_depth = 0, color_type = 0;
  png_get_IHDR(png, info, &w, &h, &bit_depth, &color_type, nullptr, nullptr, nullptr);
  const bool src_color = (color_type & PNG_COLOR_MASK_COLOR) != 0;
  int channels = 1, depth = CV_8U;
  if (flags != cv::IMREAD_GRAYSCALE) {
    if (color_type == PNG_COLOR_TYPE_RGB || color_type == PNG_COLOR_TYPE_PALETTE)
      channels = png_get_valid(png, info, PNG_INFO_tRNS) ? 4 : 3;
    else if (color_type == PNG_COLOR_TYPE_GRAY_ALPHA || color_type == PNG_COLOR_TYPE_RGB_ALPHA)
      channels = 4;
    if (bit_depth == 16) depth = CV_16U;
  }
  if (depth == CV_8U && bit_depth == 16) png_set_strip_16(png);
  else if (bit_depth == 16) png_set_swap(png);  // little-endian hosts (x86, arm64)
  if (channels < 4) png_set_strip_alpha(png);
  else png_set_tRNS_to_alpha(png);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (!src_color && bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (src_color && channels > 1) png_set_bgr(png);
  else if (channels > 1) png_set_gray_to_rgb(png);
  else if (src_color) png_set_rgb_to_gray(png, 1, 0.299, 0.587);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  const size_t row_bytes = static_cast<size_t>(w) * channels * (depth == CV_16U ? 2 : 1);
  if (png_get_rowbytes(png, info) != row_bytes) png_error(png, "unexpected row layout after conversion");
  out.create(static_cast<int>(h), static_cast<int>(w), CV_MAKETYPE(depth, channels));
  src.rows.resize(h);
  for (png_uint_32 y = 0; y < h; ++y) src.rows[y] = out.ptr(static_cast<int>(y));
  png_read_image(png, src.rows.data());
  png_read_end(png, nullptr);
  return true;
}

cv::Mat decode_png(const fs::path& p, const Loaded& l, int flags) {
  PngSource src{reinterpret_cast<const unsigned char*>(l.bytes.data()), l.bytes.size(), 0, {}, {}};
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &src, png_on_error, png_on_warning);
  if (!png) throw std::bad_alloc();
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw std::bad_alloc();
  }
  cv::Mat m;
  const bool ok = png_decode_into(png, info, src, m, flags);
  png_destroy_read_struct(&png, &info, nullptr);
  if (!ok) fail(p, "cannot decode PNG image (corrupt?): " + src.error);
  return m;
}

struct JpegErrors {
  jpeg_error_mgr mgr;
  jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
  bool corrupt = false;  // a warning that pixels are lost (data cut short, bad codes)
};

void jpeg_on_error(j_common_ptr c) {
  auto* e = reinterpret_cast<JpegErrors*>(c->err);
  (*c->err->format_message)(c, e->message);
  std::longjmp(e->jump, 1);
}

// libjpeg recovers from damaged data with a warning and grey pixels; those warnings make the
// file corrupt. Others (unknown JFIF revision, stray bytes between segments) are only logged.
void jpeg_on_message(j_common_ptr c, int level) {
  if (level >= 0) return;  // trace messages
  auto* e = reinterpret_cast<JpegErrors*>(c->err);
  const int code = c->err->msg_code;
  const bool lost = code == JWRN_HIT_MARKER || code == JWRN_JPEG_EOF || code == JWRN_HUFF_BAD_CODE ||
                    code == JWRN_ARITH_BAD_CODE || code == JWRN_MUST_RESYNC || code == JWRN_NOT_SEQUENTIAL ||
                    code == JWRN_BOGUS_PROGRESSION;
  char buf[JMSG_LENGTH_MAX];
  (*c->err->format_message)(c, buf);
  if (lost && !e->corrupt) {
    e->corrupt = true;
    std::memcpy(e->message, buf, sizeof buf);
  } else {
    spdlog::debug("libjpeg warning: {}", buf);
  }
  ++c->err->num_warnings;
}

// Returns false on an error (message in errors.message); leaves `out` empty for colour spaces
// it leaves to OpenCV (CMYK, YCCK).
bool jpeg_decode_into(jpeg_decompress_struct& cinfo, JpegErrors& errors, const Loaded& l, cv::Mat& out, int flags) {
  if (setjmp(errors.jump)) return false;
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, reinterpret_cast<const unsigned char*>(l.bytes.data()), static_cast<unsigned long>(l.bytes.size()));
  jpeg_read_header(&cinfo, TRUE);
  if (cinfo.num_components == 4) return true;
  const bool color = flags != cv::IMREAD_GRAYSCALE && cinfo.num_components > 1;
  cinfo.out_color_space = color ? JCS_EXT_BGR : JCS_GRAYSCALE;
  cinfo.out_color_components = color ? 3 : 1;
  jpeg_start_decompress(&cinfo);
  if (cinfo.output_components != (color ? 3 : 1)) ERREXIT(&cinfo, JERR_CONVERSION_NOTIMPL);
  out.create(static_cast<int>(cinfo.output_height), static_cast<int>(cinfo.output_width), color ? CV_8UC3 : CV_8UC1);
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = out.ptr(static_cast<int>(cinfo.output_scanline));
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  return true;
}

cv::Mat decode_jpeg(const fs::path& p, const Loaded& l, int flags) {
  jpeg_decompress_struct cinfo{};
  JpegErrors errors{};
  cinfo.err = jpeg_std_error(&errors.mgr);
  errors.mgr.error_exit = jpeg_on_error;
  errors.mgr.emit_message = jpeg_on_message;
  cv::Mat m;
  const bool ok = jpeg_decode_into(cinfo, errors, l, m, flags);
  jpeg_destroy_decompress(&cinfo);
  if (!ok) fail(p, std::string("cannot decode JPEG image (corrupt?): ") + errors.message);
  if (errors.corrupt) fail(p, std::string("corrupt JPEG image: ") + errors.message);
  return m;
}

cv::Mat decode(const fs::path& p, const Loaded& l, int flags) {
  cv::Mat m;
  if (l.header.format == ImageFormat::Png) m = decode_png(p, l, flags);
  else if (l.header.format == ImageFormat::Jpeg) m = decode_jpeg(p, l, flags);
  if (m.empty()) {
    cv::Mat buf(1, static_cast<int>(l.bytes.size()), CV_8U, const_cast<char*>(l.bytes.data()));
    try {
      const QuietCerr quiet;
      m = cv::imdecode(buf, flags);
    } catch (const cv::Exception& e) {
      // e.what() spans lines and names OpenCV's sources; e.err is the one-line reason.
      fail(p, std::string("cannot decode ") + to_string(l.header.format) + " image (corrupt?): " + e.err);
    }
  }
  if (m.empty()) fail(p, std::string("cannot decode ") + to_string(l.header.format) + " image (corrupt or unsupported)");
  if (m.cols != l.header.w || m.rows != l.header.h)
    failf(p, "decoded size {}x{} differs from the header's {}x{}", m.cols, m.rows, l.header.w, l.header.h);
  return m;
}

}  // namespace

ImageHeader probe_image_file(const fs::path& p) { return read_and_probe(p).header; }

static void check_color_header(const fs::path& p, const ImageHeader& h) {
  if (h.format != ImageFormat::Png && h.format != ImageFormat::Jpeg && h.format != ImageFormat::Tiff)
    failf(p, "colour images must be PNG, JPEG or TIFF, not {}", to_string(h.format));
}

ImageHeader probe_color_file(const fs::path& p) {
  const ImageHeader h = probe_image_file(p);
  check_color_header(p, h);
  return h;
}

ImageU8 load_color(const fs::path& p, bool rgba) {
  Loaded l = read_and_probe(p);
  check_color_header(p, l.header);
  cv::Mat m = decode(p, l, cv::IMREAD_UNCHANGED);
  if (m.depth() == CV_16U) m.convertTo(m, CV_8U, 1.0 / 257.0);
  if (m.depth() != CV_8U) fail(p, "colour image must be 8 or 16 bit");
  cv::Mat out;
  const int c = m.channels();
  if (rgba) {
    if (c == 1) cv::cvtColor(m, out, cv::COLOR_GRAY2RGBA);
    else if (c == 3) cv::cvtColor(m, out, cv::COLOR_BGR2RGBA);
    else if (c == 4) cv::cvtColor(m, out, cv::COLOR_BGRA2RGBA);
    else failf(p, "colour image with {} channels", c);
  } else {
    if (c == 1) cv::cvtColor(m, out, cv::COLOR_GRAY2RGB);
    else if (c == 3) cv::cvtColor(m, out, cv::COLOR_BGR2RGB);
    else if (c == 4) cv::cvtColor(m, out, cv::COLOR_BGRA2RGB);
    else failf(p, "colour image with {} channels", c);
  }
  ImageU8 img(out.cols, out.rows, out.channels());
  for (int y = 0; y < out.rows; ++y) std::memcpy(img.row(y), out.ptr(y), static_cast<size_t>(out.cols) * out.channels());
  return img;
}

// 1 channel for a range or z-depth image, 3 (x, y, z) for depth_model "xyz" (FORMAT.md).
static std::string depth_channels_text(int has, int needs) {
  return fmt::format("depth image has {} {}; {} needs {}", has, has == 1 ? "channel" : "channels",
                     needs == 3 ? "depth_model 'xyz'" : "range or z-depth", needs == 3 ? "3 (x, y, z)" : "1");
}

static void check_depth_header(const fs::path& p, const ImageHeader& h, int channels) {
  if (h.format == ImageFormat::Jpeg) fail(p, "depth cannot be JPEG (lossy, 8-bit); use 16-bit PNG, EXR, PFM or TIFF");
  if (!h.is_float && h.bit_depth != 16)
    failf(p, "{}-bit depth image; depth must be 16-bit integer or 32-bit float", h.bit_depth);
  // Checked on the header (0 = the header does not say) so nothing is decoded in vain.
  if (h.channels != 0 && h.channels != channels)
    fail(p, depth_channels_text(h.channels, channels));
}

ImageHeader probe_depth_file(const fs::path& p, int channels) {
  const ImageHeader h = probe_image_file(p);
  check_depth_header(p, h, channels);
  return h;
}

DepthImage load_depth(const fs::path& p, std::optional<double> scale, int channels) {
  Loaded l = read_and_probe(p);
  const ImageHeader& h = l.header;
  check_depth_header(p, h, channels);
  if (scale && !(std::isfinite(*scale) && *scale > 0)) failf(p, "depth scale must be finite and > 0, got {}", *scale);
  if (h.format == ImageFormat::Exr && channels == 1 && h.channels == 1) {
    // OpenCV reads a lone EXR channel as one channel only when it is named Y: R, G or B make it a
    // colour image, Z decodes as zeros, other names fail. Depth is often named Z (OpenEXR's
    // convention), so any single-letter name is read as Y.
    const std::string& name = h.exr_first_channel;
    if (name != "Y") {
      if (name.size() != 1)
        failf(p, "its only channel is named '{}'; texel reads a depth EXR's channel named Z, Y or another single letter",
              name);
      l.bytes[h.exr_first_channel_at] = 'Y';  // same length, so the file's offsets still hold
    }
  }
  cv::Mat m = decode(p, l, cv::IMREAD_UNCHANGED);
  if (m.channels() != channels) fail(p, depth_channels_text(m.channels(), channels));
  DepthImage d;
  d.format = h.format;
  double s;
  if (m.depth() == CV_16U) {
    d.integer = true;
    s = scale.value_or(0.001);
  } else if (m.depth() == CV_32F || m.depth() == CV_64F) {
    s = scale.value_or(1.0);
    if (m.depth() == CV_64F) m.convertTo(m, CV_32F);
  } else {
    fail(p, "depth must be 16-bit integer or 32-bit float");
  }
  if (channels == 3) cv::cvtColor(m, m, cv::COLOR_BGR2RGB);  // OpenCV decodes EXR as BGR
  d.values = ImageF(m.cols, m.rows, channels);
  size_t returns = 0, lost = 0, beyond = 0;  // samples with a value, those the scale made invalid, sentinels
  const float no_return = channels == 1 ? 0.0f : std::numeric_limits<float>::quiet_NaN();
  auto scaled = [&](double raw) {
    ++returns;
    // A value beyond any world texel accepts (kMaxWorldCoordinate) is a "no return" sentinel such as
    // FLT_MAX or 3e38, not a distance; one the scale puts there is the scale's fault. Both are
    // checked in double, before the cast to float could overflow.
    if (!(std::abs(raw) <= kMaxWorldCoordinate)) {
      ++beyond;
      return no_return;
    }
    const double metres = raw * s;
    if (!(std::abs(metres) <= kMaxWorldCoordinate)) {
      ++lost;
      return no_return;
    }
    const float v = static_cast<float>(metres);
    if (!(std::isfinite(v) && v != 0.0f)) ++lost;  // underflow to 0
    return v;
  };
  for (int y = 0; y < m.rows; ++y) {
    float* dst = d.values.row(y);
    const int n = m.cols * channels;
    if (d.integer) {
      const uint16_t* src = m.ptr<uint16_t>(y);
      for (int i = 0; i < n; ++i) dst[i] = (src[i] == 0 || src[i] == 65535) ? 0.0f : scaled(src[i]);
    } else {
      const float* src = m.ptr<float>(y);
      for (int i = 0; i < n; ++i) {
        const float v = src[i];
        if (channels == 1) dst[i] = (std::isfinite(v) && v > 0) ? scaled(v) : 0.0f;
        else dst[i] = std::isfinite(v) ? (v != 0 ? scaled(v) : 0.0f) : std::numeric_limits<float>::quiet_NaN();
      }
    }
  }
  if (beyond > 0)
    spdlog::warn("{}: {} of its {} depth values lie beyond {:.0g} m (a \"no return\" sentinel?) and are read as no "
                 "return",
                 p.string(), beyond, returns, kMaxWorldCoordinate);
  const std::string what = fmt::format("the depth scale {} m per unit turns {} of its {} depth values into invalid ones "
                                       "(beyond {:.0g} m or 0)",
                                       s, lost, returns, kMaxWorldCoordinate);
  if (lost > 0 && lost == returns) d.void_reason = what + ": check depth_unit_scale_factor";
  else if (lost > 0) spdlog::warn("{}: {}: check depth_unit_scale_factor", p.string(), what);
  return d;
}

ImageU8 load_mask(const fs::path& p) {
  Loaded l = read_and_probe(p);
  // One rule at every bit depth: a pixel is valid where its grey channel, or any colour channel,
  // is non-zero; alpha is ignored. (A grey conversion would round a 16-bit 255 or an 8-bit
  // (1, 0, 0) down to 0.)
  cv::Mat m = decode(p, l, cv::IMREAD_UNCHANGED);
  std::vector<cv::Mat> planes;
  cv::split(m, planes);
  const size_t colours = planes.size() >= 3 ? 3 : 1;  // grey (+ alpha) or colour (+ alpha)
  cv::Mat valid = planes[0] != 0;
  for (size_t c = 1; c < colours; ++c) valid |= planes[c] != 0;
  m = valid;
  ImageU8 img(m.cols, m.rows, 1);
  for (int y = 0; y < m.rows; ++y) std::memcpy(img.row(y), m.ptr(y), static_cast<size_t>(m.cols));
  return img;
}

std::string encode_png(const ImageU8& img) {
  configure_opencv();
  const int type = img.c == 1 ? CV_8UC1 : img.c == 3 ? CV_8UC3 : CV_8UC4;
  cv::Mat m(img.h, img.w, type, const_cast<uint8_t*>(img.data.data()));
  cv::Mat bgr;
  if (img.c == 3) cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  else if (img.c == 4) cv::cvtColor(m, bgr, cv::COLOR_RGBA2BGRA);
  else bgr = m;
  std::vector<uchar> buf;
  if (!cv::imencode(".png", bgr, buf)) throw Error("PNG encoding failed");
  return {reinterpret_cast<const char*>(buf.data()), buf.size()};
}

void save_png(const fs::path& p, const ImageU8& img) { write_file_atomic(p, encode_png(img)); }

namespace {

// The OpenCV encoder extension for an output name ("" = not an image format texel writes).
std::string output_codec(const fs::path& p) {
  const std::string ext = lower_extension(p);
  if (ext.empty() || ext == ".png") return ".png";
  if (ext == ".jpg" || ext == ".jpeg") return ".jpg";
  if (ext == ".bmp" || ext == ".tif" || ext == ".tiff") return ext;
  return "";
}

}  // namespace

void check_color_output_name(const fs::path& p) {
  if (output_codec(p).empty())
    failf(p, "cannot write '{}' images (use .png, .jpg, .jpeg, .bmp, .tif or .tiff)", escape_control(p.extension().string()));
}

bool color_output_keeps_alpha(const fs::path& p) {
  const std::string codec = output_codec(p);
  return codec == ".png" || codec == ".tif" || codec == ".tiff";
}

std::string encode_color_for(const fs::path& p, const ImageU8& img) {
  check_color_output_name(p);
  const std::string codec = output_codec(p);
  if (codec == ".png") return encode_png(img);
  configure_opencv();
  const int type = img.c == 1 ? CV_8UC1 : img.c == 3 ? CV_8UC3 : CV_8UC4;
  cv::Mat m(img.h, img.w, type, const_cast<uint8_t*>(img.data.data()));
  cv::Mat bgr;
  // JPEG and BMP have no alpha: the colour channels already hold the background where alpha is 0.
  const bool keep_alpha = codec == ".tif" || codec == ".tiff";
  if (img.c == 3) cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  else if (img.c == 4) cv::cvtColor(m, bgr, keep_alpha ? cv::COLOR_RGBA2BGRA : cv::COLOR_RGBA2BGR);
  else bgr = m;
  std::vector<uchar> buf;
  const std::vector<int> params = codec == ".jpg" ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, 95} : std::vector<int>{};
  if (!cv::imencode(codec, bgr, buf, params)) fail(p, "image encoding failed");
  return {reinterpret_cast<const char*>(buf.data()), buf.size()};
}

void save_png16(const fs::path& p, const ImageU16& img) {
  configure_opencv();
  cv::Mat m(img.h, img.w, img.c == 1 ? CV_16UC1 : CV_16UC3, const_cast<uint16_t*>(img.data.data()));
  std::vector<uchar> buf;
  if (!cv::imencode(".png", m, buf)) fail(p, "PNG encoding failed");
  write_file_atomic(p, {reinterpret_cast<const char*>(buf.data()), buf.size()});
}

std::string encode_exr(const ImageF& img) {
  configure_opencv();
  cv::Mat m(img.h, img.w, img.c == 1 ? CV_32FC1 : CV_32FC3, const_cast<float*>(img.data.data()));
  cv::Mat out;
  if (img.c == 3) cv::cvtColor(m, out, cv::COLOR_RGB2BGR);
  else out = m;
  std::vector<uchar> buf;
  const std::vector<int> params = {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT};
  if (!cv::imencode(".exr", out, buf, params)) throw Error("EXR encoding failed");
  return {reinterpret_cast<const char*>(buf.data()), buf.size()};
}

void save_exr(const fs::path& p, const ImageF& img) { write_file_atomic(p, encode_exr(img)); }

}  // namespace texel
