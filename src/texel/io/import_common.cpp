#include "texel/io/import_common.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

#include <Eigen/SVD>

#include "texel/core/error.h"
#include "texel/core/lower_case.h"
#include "texel/io/atomic_file.h"
#include "texel/model/texel_image.h"

namespace fs = std::filesystem;

namespace texel::importer {

namespace {
fs::path at_line(const fs::path& file, int line) { return fs::path(file.string() + ":" + std::to_string(line)); }
}  // namespace

std::vector<TextRow> read_text_rows(const fs::path& p, size_t max_bytes) {
  const std::string text = read_file(p, max_bytes);  // names what is there instead of a file
  std::vector<TextRow> rows;
  int line = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    ++line;
    std::string_view l(text.data() + pos, end - pos);
    if (const size_t hash = l.find('#'); hash != std::string_view::npos) l = l.substr(0, hash);
    TextRow row{line, {}};
    size_t i = 0;
    while (i < l.size()) {
      while (i < l.size() && std::isspace(static_cast<unsigned char>(l[i]))) ++i;  // also drops '\r'
      size_t j = i;
      while (j < l.size() && !std::isspace(static_cast<unsigned char>(l[j]))) ++j;
      if (j > i) row.tokens.emplace_back(l.substr(i, j - i));
      i = j;
    }
    if (!row.tokens.empty()) rows.push_back(std::move(row));
    pos = end + 1;
  }
  return rows;
}

std::string shown_token(std::string_view tok) {
  std::string out;
  for (const char ch : tok) {
    const auto u = static_cast<unsigned char>(ch);
    if (u < 0x21 || u > 0x7e) out += fmt::format("\\x{:02x}", u);
    else out += ch;
  }
  return out;
}

double parse_number(std::string_view tok, const fs::path& file, int line, std::string_view what) {
  double v = 0;
  const char* b = tok.data();
  const char* e = tok.data() + tok.size();
  if (b != e && *b == '+') ++b;  // from_chars refuses a leading '+', some writers emit it
  const auto [ptr, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || ptr != e) failf(at_line(file, line), "{}: '{}' is not a number", what, shown_token(tok));
  if (!std::isfinite(v)) failf(at_line(file, line), "{}: '{}' is not finite", what, shown_token(tok));
  return v;
}

std::vector<double> row_numbers(const TextRow& row, size_t first, size_t n, const fs::path& file, std::string_view what) {
  if (row.tokens.size() < first + n)
    failf(at_line(file, row.line), "{}: expected {} numbers, found {}", what, n,
          row.tokens.size() > first ? row.tokens.size() - first : 0);
  std::vector<double> out(n);
  for (size_t i = 0; i < n; ++i) out[i] = parse_number(row.tokens[first + i], file, row.line, what);
  return out;
}

Mat4d read_matrix4_file(const fs::path& p) {
  const auto rows = read_text_rows(p, 1 << 16);
  std::vector<double> v;
  int last_line = 0;
  for (const TextRow& r : rows) {
    for (const auto& t : r.tokens) v.push_back(parse_number(t, p, r.line, "4x4 matrix"));
    last_line = r.line;
  }
  if (v.size() != 16) failf(p, "expected a 4x4 matrix (16 numbers), found {} numbers in {} lines", v.size(), last_line);
  Mat4d m;
  for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = v[static_cast<size_t>(i)];
  return m;
}

Mat3d orthonormalized(const Mat3d& r) {
  Eigen::JacobiSVD<Mat3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

Mat4d opengl_pose_from_opencv(const Mat4d& t, const fs::path& file, std::string_view what) {
  if (!t.allFinite()) failf(file, "{}: pose holds NaN or infinite values", what);
  // Named here, at the pose: beyond it the points would overflow the floats, and the extent check
  // after loading would name the scan's depth image.
  if (!(t.block<3, 1>(0, 3).cwiseAbs().maxCoeff() <= kMaxWorldCoordinate))
    failf(file, "{}: the pose places the camera at {:.3g} {:.3g} {:.3g} m, {}", what, t(0, 3), t(1, 3), t(2, 3), beyond_world());
  // 1e-3 accepts poses printed with 4 to 6 digits; anything worse is a broken or scaled matrix.
  if (!is_rigid(t, 1e-3))
    failf(file, "{}: pose is not a rigid transform (rotation must be orthonormal with det +1, last row 0 0 0 1)", what);
  Mat4d m = t;
  m.row(3) = Vec4d(0, 0, 0, 1);
  m.block<3, 3>(0, 0) = orthonormalized(t.block<3, 3>(0, 0));
  return m * opencv_to_opengl();
}

Intrinsics from_opencv_intrinsics(double fx, double fy, double cx, double cy, int w, int h) {
  Intrinsics k;
  k.fx = fx;
  k.fy = fy;
  k.cx = cx + 0.5;
  k.cy = cy + 0.5;
  k.w = w;
  k.h = h;
  return k;
}

Intrinsics default_intrinsics_640x480(double fx, double fy, double cx, double cy, int w, int h) {
  return from_opencv_intrinsics(fx, fy, cx, cy, 640, 480).scaled_to(w, h);
}

std::string default_size_note(int w, int h) {
  return w == 640 && h == 480 ? "for 640x480 images" : fmt::format("scaled from 640x480 to the {}x{} images", w, h);
}

namespace {
std::vector<fs::path> list_with(const fs::path& dir, const std::vector<std::string>& exts, bool files_only) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code type_ec;
    if (files_only && !it->is_regular_file(type_ec)) continue;
    if (std::find(exts.begin(), exts.end(), lower_extension(it->path())) != exts.end()) out.push_back(it->path());
  }
  if (ec) fail(dir, "cannot list folder: " + ec.message());
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

std::vector<fs::path> list_files(const fs::path& dir, const std::vector<std::string>& exts) {
  return list_with(dir, exts, true);
}

std::vector<fs::path> list_entries(const fs::path& dir, const std::vector<std::string>& exts) {
  return list_with(dir, exts, false);
}

bool present(const fs::path& p) {
  std::error_code ec;
  return fs::exists(fs::symlink_status(p, ec));
}

}  // namespace texel::importer
