#include "texel/io/image_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <mutex>

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <spdlog/spdlog.h>

#include "texel/core/error.h"
#include "texel/io/atomic_file.h"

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

cv::Mat decode(const fs::path& p, const Loaded& l, int flags) {
  cv::Mat buf(1, static_cast<int>(l.bytes.size()), CV_8U, const_cast<char*>(l.bytes.data()));
  cv::Mat m;
  try {
    m = cv::imdecode(buf, flags);
  } catch (const cv::Exception& e) {
    // e.what() spans lines and names OpenCV's sources; e.err is the one-line reason.
    fail(p, std::string("cannot decode ") + to_string(l.header.format) + " image (corrupt?): " + e.err);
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

static void check_depth_header(const fs::path& p, const ImageHeader& h, int channels) {
  if (h.format == ImageFormat::Jpeg) fail(p, "depth cannot be JPEG (lossy, 8-bit); use 16-bit PNG, EXR, PFM or TIFF");
  if (!h.is_float && h.bit_depth != 16)
    failf(p, "{}-bit depth image; depth must be 16-bit integer or 32-bit float", h.bit_depth);
  // Checked on the header (0 = the header does not say) so nothing is decoded in vain.
  if (h.channels != 0 && h.channels != channels)
    failf(p, "depth image has {} channels, expected {}", h.channels, channels);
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
  cv::Mat m = decode(p, l, cv::IMREAD_UNCHANGED);
  if (m.channels() != channels) failf(p, "depth image has {} channels, expected {}", m.channels(), channels);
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
  size_t returns = 0, lost = 0;  // samples with a value, and those the scale made invalid
  auto scaled = [&](double raw) {
    const float v = static_cast<float>(raw * s);
    ++returns;
    if (!(std::isfinite(v) && v != 0.0f)) ++lost;  // overflow to infinity or underflow to 0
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
  if (lost > 0)
    spdlog::warn("{}: the depth scale {} m per unit turns {} of its {} depth values into invalid ones (beyond float range "
                 "or 0){}: check depth_unit_scale_factor",
                 p.string(), s, lost, returns, lost == returns ? ", the scan has no returns" : "");
  return d;
}

ImageU8 load_mask(const fs::path& p) {
  Loaded l = read_and_probe(p);
  cv::Mat m = decode(p, l, cv::IMREAD_GRAYSCALE);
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
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (ext.empty() || ext == ".png") return ".png";
  if (ext == ".jpg" || ext == ".jpeg") return ".jpg";
  if (ext == ".bmp" || ext == ".tif" || ext == ".tiff") return ext;
  return "";
}

}  // namespace

void check_color_output_name(const fs::path& p) {
  if (output_codec(p).empty())
    throw Error(fmt::format("{}: cannot write '{}' images (use .png, .jpg, .jpeg, .bmp, .tif or .tiff)", p.string(),
                            p.extension().string()));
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
  if (!cv::imencode(codec, bgr, buf, params)) throw Error(fmt::format("{}: image encoding failed", p.string()));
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
