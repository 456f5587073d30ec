// Stanford 3D Scanning Repository range scans: ASCII PLY files holding the points and a
// `range_grid` (num_cols x num_rows cells of 0 or 1 vertex index, row 0 at the bottom), and a
// .conf whose `bmesh FILE tx ty tz qx qy qz qw` lines register them. Conventions (the conf's
// quaternion quirk included): tests/data/stanford-bunny-range/SOURCE.md.
//
// The Cyberware scanner is not a pinhole camera (columns are a linear sweep), so each scan is a
// structured xyz grid (depth_model "xyz"). Its sensor frame is the scan frame moved kStandoff
// along +z: the scanner looked along the scan frame's -z (the other scans' points lie behind each
// scan's surface in z), and from 1 m the rays are within ~11 degrees of the true, nearly parallel
// ones. There is no colour: a 2x2 neutral grey image whose camera sees every point.
#include <charconv>
#include <cmath>
#include <map>

#include <fmt/format.h>

#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/core/lower_case.h"
#include "texel/io/atomic_file.h"
#include "texel/io/image_probe.h"
#include "texel/io/import_common.h"
#include "texel/io/importers.h"

namespace fs = std::filesystem;

namespace texel {

namespace {

constexpr double kStandoff = 1.0;        // metres from the scan frame's origin to the sensor, along +z
constexpr uint8_t kGrey = 180;           // the neutral colour of uncoloured scans
constexpr double kSigma0 = 0.0002;       // range noise: the registered scans agree to ~0.4 mm median
constexpr int64_t kMaxVertices = 50'000'000;

struct ConfEntry {
  std::string file;
  Mat4d world_from_scan;
  int line;
};

std::vector<fs::path> conf_files(const fs::path& dir) { return importer::list_files(dir, {".conf"}); }

// A .conf's lines, tokenised as read_conf and detect_stanford both see them.
std::vector<importer::TextRow> conf_rows(const fs::path& p) { return importer::read_text_rows(p, 1 << 20); }

// The keywords of a scan entry (`bmesh` in the repository's files, `mesh` in older ones).
bool is_scan_keyword(const std::string& kw) { return kw == "bmesh" || kw == "mesh"; }

std::vector<ConfEntry> read_conf(const fs::path& p) {
  std::vector<ConfEntry> out;
  std::map<std::string, int> listed;  // scan file -> its line
  for (const auto& r : conf_rows(p)) {
    const std::string& kw = r.tokens[0];
    if (kw == "camera") continue;  // the viewer's camera, not a scan
    const fs::path where = p.string() + ":" + std::to_string(r.line);
    if (!is_scan_keyword(kw)) failf(where, "unknown keyword '{}' (expected bmesh, mesh or camera)", kw);
    if (r.tokens.size() != 9) failf(where, "expected '{} FILE tx ty tz qx qy qz qw', found {} fields", kw, r.tokens.size());
    const auto v = importer::row_numbers(r, 2, 7, p, "pose");
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (std::abs(q.norm() - 1) > 1e-3) failf(where, "quaternion has norm {:.6f}, not 1 (not a rotation)", q.norm());
    // bun.conf's quirk: the rotation maps world to scan, so X_world = R(q)^T X_scan + t.
    Mat4d m = Mat4d::Identity();
    m.block<3, 3>(0, 0) = q.normalized().toRotationMatrix().transpose();
    m.block<3, 1>(0, 3) = Vec3d(v[0], v[1], v[2]);
    if (!(m.block<3, 1>(0, 3).cwiseAbs().maxCoeff() <= kMaxWorldCoordinate))
      failf(where, "translation {} {} {} lies {}", v[0], v[1], v[2], beyond_world());
    // A scan listed twice would be two scans of one capture at two poses, one of them wrong.
    if (const auto [it, fresh] = listed.emplace(fs::path(r.tokens[1]).lexically_normal().string(), r.line); !fresh)
      failf(where, "lists {} again (first at line {})", r.tokens[1], it->second);
    out.push_back({r.tokens[1], m, r.line});
  }
  if (out.empty()) fail(p, "no 'bmesh' lines");
  return out;
}

// A cursor over the whitespace-separated tokens of a PLY body.
struct Tokens {
  const char* p;
  const char* end;
  const fs::path& file;

  std::string_view next(const char* what) {
    while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
    const char* b = p;
    while (p < end && !std::isspace(static_cast<unsigned char>(*p))) ++p;
    if (b == p) failf(file, "truncated: the file ends inside {}", what);
    return {b, static_cast<size_t>(p - b)};
  }
  double number(const char* what) {
    const std::string_view t = next(what);
    double v = 0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || ptr != t.data() + t.size() || !std::isfinite(v)) failf(file, "{}: '{}' is not a number", what, importer::shown_token(t));
    return v;
  }
  int64_t integer(const char* what) {
    const std::string_view t = next(what);
    int64_t v = 0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || ptr != t.data() + t.size()) failf(file, "{}: '{}' is not an integer", what, t);
    return v;
  }
};

struct PlyElement {
  std::string name;
  int64_t count = 0;
  std::vector<std::string> props;  // names; list properties are named "list:NAME"
};

struct RangeScan {
  int cols = 0, rows = 0;
  std::vector<Vec3f> points;
  std::vector<int64_t> cell_vertex;  // per grid cell (PLY order: row 0 at the bottom), -1 = none
};

RangeScan read_range_ply(const fs::path& p) {
  const std::string text = read_file(p);
  const size_t hdr_end = text.find("end_header");
  if (text.rfind("ply", 0) != 0 || hdr_end == std::string::npos) fail(p, "not a PLY file (no 'ply' ... 'end_header')");
  RangeScan scan;
  std::vector<PlyElement> elems;
  {
    std::string header(text.data(), hdr_end);
    size_t pos = 0;
    while (pos < header.size()) {
      size_t e = header.find('\n', pos);
      if (e == std::string::npos) e = header.size();
      std::vector<std::string> t;
      const std::string line = header.substr(pos, e - pos);
      for (size_t i = 0; i < line.size();) {
        while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
        size_t j = i;
        while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
        if (j > i) t.push_back(line.substr(i, j - i));
        i = j;
      }
      pos = e + 1;
      if (t.empty()) continue;
      if (t[0] == "format" && (t.size() < 2 || t[1] != "ascii"))
        failf(p, "PLY format '{}' is not supported (only ASCII range-grid PLY)", t.size() > 1 ? t[1] : "");
      if (t[0] == "obj_info" && t.size() >= 3 && (t[1] == "num_cols" || t[1] == "num_rows")) {
        int v = 0;
        const auto [ptr, ec] = std::from_chars(t[2].data(), t[2].data() + t[2].size(), v);
        if (ec != std::errc() || v <= 0) failf(p, "obj_info {} '{}' must be a positive integer", t[1], t[2]);
        (t[1] == "num_cols" ? scan.cols : scan.rows) = v;
      } else if (t[0] == "element") {
        if (t.size() != 3) fail(p, "malformed 'element' line");
        int64_t n = 0;
        const auto [ptr, ec] = std::from_chars(t[2].data(), t[2].data() + t[2].size(), n);
        if (ec != std::errc() || n < 0 || n > kMaxVertices * 10) failf(p, "element {} has an invalid count '{}'", t[1], t[2]);
        elems.push_back({t[1], n, {}});
      } else if (t[0] == "property") {
        if (elems.empty()) fail(p, "'property' before any 'element'");
        elems.back().props.push_back(t.size() >= 5 && t[1] == "list" ? "list:" + t[4] : t.back());
      }
    }
  }
  if (scan.cols <= 0 || scan.rows <= 0) fail(p, "no 'obj_info num_cols' / 'num_rows': not a range scan");
  if (int64_t(scan.cols) * scan.rows > max_image_pixels())
    failf(p, "range grid {}x{} is larger than the limit of {} cells", scan.cols, scan.rows, max_image_pixels());
  const size_t cells = static_cast<size_t>(scan.cols) * scan.rows;

  const char* body = text.data() + hdr_end + std::string_view("end_header").size();
  Tokens tok{body, text.data() + text.size(), p};
  bool have_vertices = false, have_grid = false;
  for (const PlyElement& el : elems) {
    if (el.name == "vertex") {
      int ix = -1, iy = -1, iz = -1;
      for (size_t k = 0; k < el.props.size(); ++k) {
        if (el.props[k].rfind("list:", 0) == 0) fail(p, "vertex list properties are not supported");
        if (el.props[k] == "x") ix = static_cast<int>(k);
        if (el.props[k] == "y") iy = static_cast<int>(k);
        if (el.props[k] == "z") iz = static_cast<int>(k);
      }
      if (ix < 0 || iy < 0 || iz < 0) fail(p, "vertex element lacks x, y or z");
      if (el.count > kMaxVertices) failf(p, "{} vertices is more than the limit of {}", el.count, kMaxVertices);
      scan.points.resize(static_cast<size_t>(el.count));
      std::vector<double> row(el.props.size());
      for (size_t i = 0; i < scan.points.size(); ++i) {
        auto& pt = scan.points[i];
        for (double& v : row) v = tok.number("a vertex");
        // Beyond float range a coordinate would become inf and every derived number NaN.
        for (int c : {ix, iy, iz})
          if (!(std::abs(row[static_cast<size_t>(c)]) <= kMaxWorldCoordinate))
            failf(p, "vertex {} ({} {} {}) lies {}", i, row[static_cast<size_t>(ix)], row[static_cast<size_t>(iy)],
                  row[static_cast<size_t>(iz)], beyond_world());
        pt = Vec3f(static_cast<float>(row[static_cast<size_t>(ix)]), static_cast<float>(row[static_cast<size_t>(iy)]),
                   static_cast<float>(row[static_cast<size_t>(iz)]));
      }
      have_vertices = true;
    } else if (el.name == "range_grid") {
      if (static_cast<size_t>(el.count) != cells)
        failf(p, "range_grid has {} cells but num_cols x num_rows is {}x{}", el.count, scan.cols, scan.rows);
      if (!have_vertices) fail(p, "range_grid comes before the vertices");
      scan.cell_vertex.assign(cells, -1);
      for (size_t c = 0; c < cells; ++c) {
        const int64_t n = tok.integer("the range grid");
        if (n < 0 || n > 255) failf(p, "range grid cell {} has an invalid index count {}", c, n);
        for (int64_t k = 0; k < n; ++k) {
          const int64_t idx = tok.integer("the range grid");
          if (idx < 0 || idx >= static_cast<int64_t>(scan.points.size()))
            failf(p, "range grid cell {} names vertex {}, but there are {}", c, idx, scan.points.size());
          if (k == 0) scan.cell_vertex[c] = idx;  // cells hold at most one sample in practice
        }
      }
      have_grid = true;
    } else {
      for (int64_t i = 0; i < el.count; ++i)
        for (const auto& prop : el.props) {
          if (prop.rfind("list:", 0) == 0) {
            const int64_t n = tok.integer("a list");
            if (n < 0 || n > 1 << 20) failf(p, "element {} has an invalid list length {}", el.name, n);
            for (int64_t k = 0; k < n; ++k) tok.next("a list");
          } else {
            tok.next("an element");
          }
        }
    }
  }
  if (!have_vertices || !have_grid) fail(p, "PLY lacks a vertex or a range_grid element");
  return scan;
}

TexelImage make_scan(const std::string& name, const fs::path& path, const RangeScan& rs, const Mat4d& world_from_scan,
                     double standoff) {
  TexelImage s;
  s.name = name;
  s.depth_path = path;
  s.grid.model = DepthModel::Xyz;
  s.grid.w = rs.cols;
  s.grid.h = rs.rows;
  s.source_depth_type = DepthType::Range;
  s.range.assign(static_cast<size_t>(rs.cols) * rs.rows, 0.0f);
  s.xyz_rays.assign(s.range.size(), Vec3f::Zero());
  double max_tan = 1e-6;
  for (int row = 0; row < rs.rows; ++row)
    for (int col = 0; col < rs.cols; ++col) {
      const int64_t vi = rs.cell_vertex[static_cast<size_t>(row) * rs.cols + col];
      if (vi < 0) continue;
      // Sensor axes are the scan's, moved `standoff` along +z (OpenGL: looking along -z).
      const Vec3d p = rs.points[static_cast<size_t>(vi)].cast<double>() - Vec3d(0, 0, standoff);
      const double r = p.norm();
      const int v = rs.rows - 1 - row;  // PLY row 0 is the bottom; image row 0 is the top
      s.range[s.index(col, v)] = static_cast<float>(r);
      s.xyz_rays[s.index(col, v)] = (p / r).cast<float>();
      max_tan = std::max({max_tan, std::abs(p.x() / p.z()), std::abs(p.y() / p.z())});
    }
  Mat4d sensor_in_scan = Mat4d::Identity();
  sensor_in_scan(2, 3) = standoff;
  s.world_from_color = world_from_scan * sensor_in_scan;
  s.color = ImageU8(2, 2, 3, kGrey);
  s.color_placeholder = true;
  s.color_intrinsics.w = s.color_intrinsics.h = 2;
  s.color_intrinsics.cx = s.color_intrinsics.cy = 1.0;
  // Every point projects inside the 2x2 image, so texture coordinates stay in [0, 1].
  s.color_intrinsics.fx = s.color_intrinsics.fy = 0.98 / max_tan;
  s.noise.sigma0 = kSigma0;
  s.noise.sigma1 = 0.0;
  s.finalize();
  return s;
}

}  // namespace

// A .conf with a line that read_conf takes for a scan entry (its keyword, whatever whitespace
// follows): the entry itself is checked by the loader, which names the line.
bool detect_stanford(const fs::path& dir) {
  for (const auto& c : conf_files(dir))
    for (const auto& r : conf_rows(c))
      if (is_scan_keyword(r.tokens[0])) return true;
  return false;
}

void explain_stanford(const fs::path& dir) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (lower_extension(it->path()) != ".conf") continue;
    const fs::path& conf = it->path();
    std::error_code type_ec;
    if (!fs::is_regular_file(conf, type_ec))
      fail(conf, type_ec ? "not a readable Stanford .conf: " + type_ec.message()
                         : std::string("not a readable Stanford .conf (a folder or a special file)"));
    if (read_conf(conf).empty())  // throws, naming the line, where a line is not a scan entry
      fail(conf, "lists no scans: a Stanford .conf needs 'bmesh FILE tx ty tz qx qy qz qw' lines");
  }
}

TexelModel load_stanford(const fs::path& dir, const LoadOptions&) {
  const auto confs = conf_files(dir);
  if (confs.empty()) fail(dir, "no .conf file");
  if (confs.size() > 1) spdlog::warn("{}: several .conf files; using {}", dir.string(), confs.front().filename().string());
  const fs::path conf = confs.front();
  std::vector<std::pair<ConfEntry, RangeScan>> scans;
  std::vector<std::string> missing;
  std::error_code ec;
  for (const ConfEntry& e : read_conf(conf)) {
    const fs::path p = dir / e.file;
    if (!fs::exists(p, ec)) {
      missing.push_back(e.file);
      continue;
    }
    scans.emplace_back(e, read_range_ply(p));
  }
  // A subset of a scan repository is usable; say once what it lacks rather than skip silently.
  if (!missing.empty() && !scans.empty())
    spdlog::warn("{}: {} of the scans it lists {} not present and left out: {}", conf.string(), missing.size(),
                 missing.size() == 1 ? "is" : "are",
                 missing.size() <= 4 ? fmt::format("{}", fmt::join(missing, ", "))
                                     : fmt::format("{}, ... ({} more)", fmt::join(missing.begin(), missing.begin() + 3, ", "),
                                                   missing.size() - 3));
  if (scans.empty()) failf(conf, "none of the {} listed scans is present", read_conf(conf).size());
  // One standoff for every scan; pushed back only if some point would be behind the sensor.
  double zmax = -1e300;
  for (const auto& [e, rs] : scans)
    for (const auto& pt : rs.points) zmax = std::max(zmax, static_cast<double>(pt.z()));
  const double standoff = std::max(kStandoff, zmax + 0.1 * kStandoff);
  TexelModel model;
  model.root = dir;
  for (const auto& [e, rs] : scans)
    model.scans.push_back(make_scan(fs::path(e.file).stem().string(), dir / e.file, rs, e.world_from_scan, standoff));
  spdlog::info("stanford: {} scans from {}", model.scans.size(), conf.filename().string());
  return model;
}

}  // namespace texel
