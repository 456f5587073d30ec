// KITTI object benchmark layout: velodyne/ID.bin (float32 x y z reflectance, lidar axes x forward,
// y left, z up), image_2/ID.png (rectified left colour camera), calib/ID.txt (P2, R0_rect,
// Tr_velo_to_cam; or the tracking benchmark's R_rect, Tr_velo_cam, written without a colon). Conventions: tests/data/kitti-object-000000/SOURCE.md.
//
// One texel image per frame. Its range grid is the lidar's own spherical grid, binned from the
// points: rows are elevation bins (64, one per laser ring on average) over the elevations of the
// points in the grid's azimuth window; columns are azimuth bins of about the lidar's firing pitch
// over the azimuths of the points the colour camera sees, plus a margin; a cell keeps its
// nearest point's range. Projecting the points into the camera instead would fill under 5 % of
// the image. Colour comes from the camera through depth_to_color; world = the colour camera.
#include <bit>
#include <cmath>
#include <cstring>
#include <map>

#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/io/atomic_file.h"
#include "texel/io/image_io.h"
#include "texel/io/import_common.h"
#include "texel/io/importers.h"

namespace fs = std::filesystem;

namespace texel {

namespace {

constexpr int kRows = 64;                        // HDL-64E laser rings
constexpr double kAzPitch = 0.17 * M_PI / 180;   // ~ HDL-64E horizontal step at 10 Hz
constexpr double kAzMargin = 2.0 * M_PI / 180;   // beyond the camera's field of view, each side
constexpr double kSigma0 = 0.02;                 // HDL-64E range accuracy (one sigma), metres
constexpr size_t kMaxBinBytes = size_t(256) << 20;

using Mat34 = Eigen::Matrix<double, 3, 4>;

struct Calib {
  Mat34 p2;
  Mat3d r0;
  Mat34 tr;
};

Calib read_calib(const fs::path& p) {
  // "KEY: numbers" (object benchmark) or "KEY numbers" (tracking: R_rect, Tr_velo_cam); the
  // numbers are parsed only for the keys used, so other lines (calib_time: a date) do not matter.
  std::map<std::string, importer::TextRow> rows;
  for (auto& r : importer::read_text_rows(p, 1 << 20)) {
    std::string key = r.tokens[0];
    if (key.back() == ':') key.pop_back();
    if (!key.empty()) rows[key] = std::move(r);  // the last line of a key, as before
  }
  auto get = [&](std::initializer_list<const char*> names, size_t n) {
    for (const char* name : names)
      if (auto it = rows.find(name); it != rows.end()) {
        const importer::TextRow& r = it->second;
        if (r.tokens.size() - 1 != n) failf(p, "'{}' must hold {} numbers, found {}", name, n, r.tokens.size() - 1);
        return importer::row_numbers(r, 1, n, p, name);
      }
    std::string also;
    for (auto it = names.begin() + 1; it != names.end(); ++it) also += fmt::format(" or '{}'", *it);
    failf(p, "missing '{}:'{}", *names.begin(), also);
  };
  Calib c;
  const auto p2 = get({"P2"}, 12), r0 = get({"R0_rect", "R_rect"}, 9), tr = get({"Tr_velo_to_cam", "Tr_velo_cam"}, 12);
  for (int i = 0; i < 12; ++i) c.p2(i / 4, i % 4) = p2[static_cast<size_t>(i)];
  for (int i = 0; i < 9; ++i) c.r0(i / 3, i % 3) = r0[static_cast<size_t>(i)];
  for (int i = 0; i < 12; ++i) c.tr(i / 4, i % 4) = tr[static_cast<size_t>(i)];
  if (!(c.p2(0, 0) > 0) || !(c.p2(1, 1) > 0)) failf(p, "P2 focal lengths must be > 0 (fx {}, fy {})", c.p2(0, 0), c.p2(1, 1));
  if (c.p2(0, 1) != 0 || c.p2(1, 0) != 0 || c.p2(2, 0) != 0 || c.p2(2, 1) != 0 || c.p2(2, 2) != 1)
    fail(p, "P2 is not a rectified projection matrix K [I | t] (no skew, last row 0 0 1 t)");
  auto rigid = [&](const Mat3d& r, const char* name) {
    Mat4d m = Mat4d::Identity();
    m.block<3, 3>(0, 0) = r;
    if (!is_rigid(m, 1e-3)) failf(p, "'{}' is not a rotation (orthonormal, det +1)", name);
  };
  rigid(c.r0, "R0_rect");
  rigid(c.tr.block<3, 3>(0, 0), "Tr_velo_to_cam");
  return c;
}

std::vector<Vec3f> read_points(const fs::path& p) {
  const std::string bytes = read_file(p, kMaxBinBytes);
  if (bytes.empty()) fail(p, "empty file (no lidar points)");
  if (bytes.size() % 16 != 0)
    failf(p, "size {} bytes is not a multiple of 16 (float32 x, y, z, reflectance per point)", bytes.size());
  static_assert(std::endian::native == std::endian::little, "KITTI .bin files are little-endian");
  std::vector<Vec3f> pts(bytes.size() / 16);
  size_t beyond = 0, not_finite = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    float v[3];
    std::memcpy(v, bytes.data() + 16 * i, sizeof v);
    pts[i] = Vec3f(v[0], v[1], v[2]);
    // As depth images' sentinels (FORMAT.md): a point beyond any world texel accepts (FLT_MAX) or
    // not a number is no return, not a distance.
    if (!pts[i].allFinite()) {
      pts[i] = Vec3f::Zero();
      ++not_finite;
    } else if (!(pts[i].cast<double>().norm() <= kMaxWorldCoordinate)) {
      pts[i] = Vec3f::Zero();
      ++beyond;
    }
  }
  if (beyond > 0)
    spdlog::warn("{}: {} of its {} points lie beyond {:.0g} m (a \"no return\" sentinel?) and are read as no return",
                 p.string(), beyond, pts.size(), kMaxWorldCoordinate);
  if (not_finite > 0)
    spdlog::warn("{}: {} of its {} points are NaN or infinite and are read as no return", p.string(), not_finite,
                 pts.size());
  return pts;
}

// Lidar axes (x forward, y left, z up) from texel sensor axes (x right, y up, looking along -z),
// so that the spherical ray (sin az cos el, sin el, -cos az cos el) has az = 0 straight ahead.
Mat4d lidar_from_sensor() {
  Mat4d m = Mat4d::Zero();
  m(0, 2) = -1;
  m(1, 0) = -1;
  m(2, 1) = 1;
  m(3, 3) = 1;
  return m;
}

TexelImage load_frame(const fs::path& dir, const std::string& id) {
  std::error_code ec;
  const fs::path bin = dir / "velodyne" / (id + ".bin");
  const fs::path calib_path = dir / "calib" / (id + ".txt");
  fs::path image = dir / "image_2" / (id + ".png");
  if (!fs::exists(image, ec)) image = dir / "image_2" / (id + ".jpg");
  if (!fs::exists(calib_path, ec)) fail(calib_path, "missing calibration file");
  if (!fs::exists(image, ec)) fail(dir / "image_2" / (id + ".png"), "missing colour image");
  const Calib c = read_calib(calib_path);

  TexelImage s;
  s.name = id;
  s.color_path = image;
  s.depth_path = bin;
  s.color = load_color(image);
  const double fx = c.p2(0, 0), fy = c.p2(1, 1), cx = c.p2(0, 2), cy = c.p2(1, 2);
  s.color_intrinsics = importer::from_opencv_intrinsics(fx, fy, cx, cy, s.color.w, s.color.h);
  if (const std::string why = implausible_intrinsics(s.color_intrinsics); !why.empty()) fail(calib_path, "P2: " + why);
  // P2 = K [I | t2]: t2 is the rectified camera 2's offset from the reference camera 0.
  const double t2z = c.p2(2, 3), t2y = (c.p2(1, 3) - cy * t2z) / fy, t2x = (c.p2(0, 3) - cx * t2z) / fx;
  Mat4d cam_from_rect = Mat4d::Identity(), rect_from_ref = Mat4d::Identity(), ref_from_lidar = Mat4d::Identity();
  cam_from_rect.block<3, 1>(0, 3) = Vec3d(t2x, t2y, t2z);
  rect_from_ref.block<3, 3>(0, 0) = c.r0;
  ref_from_lidar.block<3, 4>(0, 0) = c.tr;
  const Mat4d cam_from_lidar = cam_from_rect * rect_from_ref * ref_from_lidar;  // OpenCV axes
  Mat4d d2c = opencv_to_opengl() * cam_from_lidar * lidar_from_sensor();
  d2c.block<3, 3>(0, 0) = importer::orthonormalized(d2c.block<3, 3>(0, 0));
  s.world_from_color = Mat4d::Identity();
  s.color_from_depth = d2c;

  const std::vector<Vec3f> pts = read_points(bin);
  // The azimuth window: the points the colour camera sees, plus a margin.
  double az_lo = 1e9, az_hi = -1e9;
  std::vector<double> az(pts.size()), el(pts.size()), range(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    const Vec3d q = pts[i].cast<double>();
    range[i] = q.norm();
    if (!(range[i] > 0) || !std::isfinite(range[i])) continue;
    az[i] = std::atan2(-q.y(), q.x());
    el[i] = std::asin(std::clamp(q.z() / range[i], -1.0, 1.0));
    const Vec3d pc = (cam_from_lidar * q.homogeneous()).head<3>();
    if (pc.z() < 0.1) continue;
    const double u = fx * pc.x() / pc.z() + cx + 0.5, v = fy * pc.y() / pc.z() + cy + 0.5;
    if (u >= 0 && u < s.color.w && v >= 0 && v < s.color.h) {
      az_lo = std::min(az_lo, az[i]);
      az_hi = std::max(az_hi, az[i]);
    }
  }
  if (az_lo > az_hi) fail(bin, "no lidar point projects into the colour image (check calib and image_2)");
  az_lo -= kAzMargin;
  az_hi += kAzMargin;
  if (az_hi - az_lo > M_PI) fail(bin, "the camera's field of view spans over 180 degrees of azimuth; calibration looks wrong");
  const int w = static_cast<int>(std::ceil((az_hi - az_lo) / kAzPitch));
  double el_lo = 1e9, el_hi = -1e9;
  for (size_t i = 0; i < pts.size(); ++i)
    if (range[i] > 0 && az[i] >= az_lo && az[i] < az_lo + w * kAzPitch) {
      el_lo = std::min(el_lo, el[i]);
      el_hi = std::max(el_hi, el[i]);
    }
  if (!(el_hi > el_lo)) fail(bin, "the lidar points in the camera's view span no elevation range");

  s.grid.model = DepthModel::Spherical;
  s.grid.w = w;
  s.grid.h = kRows;
  s.grid.sphere = {az_lo, az_lo + w * kAzPitch, el_lo, el_hi};
  s.source_depth_type = DepthType::Range;
  s.range.assign(static_cast<size_t>(w) * kRows, 0.0f);
  const double el_pitch = (el_hi - el_lo) / kRows;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (!(range[i] > 0)) continue;
    const int u = static_cast<int>(std::floor((az[i] - az_lo) / kAzPitch));
    if (u < 0 || u >= w) continue;
    const int v = std::clamp(static_cast<int>(std::floor((el_hi - el[i]) / el_pitch)), 0, kRows - 1);
    float& cell = s.range[s.index(u, v)];
    if (cell == 0.0f || range[i] < cell) cell = static_cast<float>(range[i]);
  }
  s.noise.sigma0 = kSigma0;
  s.noise.sigma1 = 0.0;
  s.finalize();
  spdlog::info("kitti {}: {} points, grid {}x{} (azimuth {:.1f}..{:.1f} deg, elevation {:.1f}..{:.1f} deg), {} cells filled",
               id, pts.size(), w, kRows, az_lo * 180 / M_PI, az_hi * 180 / M_PI, el_lo * 180 / M_PI, el_hi * 180 / M_PI,
               s.valid_count());
  return s;
}

}  // namespace

bool detect_kitti(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir / "velodyne", ec) && fs::is_directory(dir / "calib", ec) &&
         fs::is_directory(dir / "image_2", ec);
}

TexelModel load_kitti(const fs::path& dir, const LoadOptions&) {
  const auto bins = importer::list_files(dir / "velodyne", {".bin"});
  if (bins.empty()) fail(dir / "velodyne", "no .bin lidar scans");
  TexelModel model;
  model.root = dir;
  Progress progress("load", bins.size());
  for (const auto& b : bins) {
    model.scans.push_back(load_frame(dir, b.stem().string()));
    progress.step();
  }
  return model;
}

}  // namespace texel
