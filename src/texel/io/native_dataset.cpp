// The native format: nerfstudio transforms.json plus texel keys (FORMAT.md).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <utility>

#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/io/json_write.h"
#include "texel/io/image_io.h"
#include "texel/io/import_common.h"
#include "texel/io/json_parse.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace texel {

namespace {

// model.metadata holds transforms_test.json's unknown top-level keys under this key (TexelModel
// has one metadata object); the writer puts them back at that file's top level.
constexpr const char* kTestMetadataKey = "texel_test_metadata";

const std::set<std::string> kFrameKeys = {
    "file_path", "depth_file_path", "transform_matrix", "mask_path", "fl_x", "fl_y", "cx", "cy", "w", "h",
    "camera_angle_x", "camera_angle_y", "camera_model", "k1", "k2", "k3", "k4", "p1", "p2",
    "depth_unit_scale_factor", "depth_type", "depth_model", "depth_intrinsics", "depth_to_color", "range_noise",
    "texel_color_placeholder"};

// Key lookup with per-frame precedence over the top level (and then a fallback object).
struct Keys {
  const json& frame;
  const json& top;
  const json* fallback;
  const fs::path& file;
  std::string where;  // "frame 3 (images/003.png)"

  // The level whose focal length the frame takes (frame, top, fallback; null when none gives
  // one): the nearest that gives 'fl_x' or 'camera_angle_x', with its 'fl_y' or
  // 'camera_angle_y', so a frame's own camera_angle_x is not overruled by an inherited fl_x.
  const json* focal_level() const {
    for (const json* level : {&frame, &top, fallback})
      if (level && gives_focal(*level)) return level;
    return nullptr;
  }
  static bool gives_focal(const json& level) {
    return level.is_object() && (level.contains("fl_x") || level.contains("camera_angle_x"));
  }
  const json* find(const char* key) const {
    if (frame.is_object() && frame.contains(key)) return &frame.at(key);
    if (top.is_object() && top.contains(key)) return &top.at(key);
    if (fallback && fallback->is_object() && fallback->contains(key)) return &fallback->at(key);
    return nullptr;
  }
  [[noreturn]] void bad(const std::string& msg) const { fail(file, where.empty() ? msg : where + ": " + msg); }
  std::optional<double> number(const char* key) const {
    const json* j = find(key);
    if (!j) return std::nullopt;
    if (!j->is_number()) bad(fmt::format("'{}' must be a number, got {}", key, j->type_name()));
    const double v = j->get<double>();
    if (!std::isfinite(v)) bad(fmt::format("'{}' is not finite", key));
    return v;
  }
  // An image dimension: a whole number of pixels in 1..65536 (the limit image headers get).
  std::optional<int> size(const char* key) const {
    const auto v = number(key);
    if (!v) return std::nullopt;
    if (!(*v >= 1 && *v <= 65536 && *v == std::floor(*v)))
      bad(fmt::format("'{}' must be a whole number of pixels in 1..65536, got {}", key, *v));
    return static_cast<int>(*v);
  }
  std::optional<std::string> string(const char* key) const {
    const json* j = find(key);
    if (!j) return std::nullopt;
    if (!j->is_string()) bad(fmt::format("'{}' must be a string, got {}", key, j->type_name()));
    // A path would be cut at the NUL by the file system (and open another file).
    if (j->get_ref<const std::string&>().find('\0') != std::string::npos)
      bad(fmt::format("'{}' holds a NUL character (\\u0000)", key));
    return j->get<std::string>();
  }
};

json parse_json_file(const fs::path& p) {
  const std::string text = read_file(p, size_t(256) << 20);
  json j = parse_json_text(text, p);
  if (!j.is_object()) failf(p, "expected a JSON object at top level, got {}", j.type_name());
  return j;
}

Mat4d parse_matrix(const json& j, const Keys& k, const char* key) {
  auto bad = [&](const std::string& m) { k.bad(fmt::format("'{}' {}", key, m)); };
  if (j.is_array() && j.size() == 16 && std::all_of(j.begin(), j.end(), [](const json& v) { return v.is_number(); }))
    bad("must be 4 rows of 4 numbers, got a flat list of 16 numbers");
  if (!j.is_array() || (j.size() != 4 && j.size() != 3))
    bad(fmt::format("must be a 4x4 array of rows, got {}", j.is_array() ? fmt::format("{} rows", j.size()) : j.type_name()));
  Mat4d m = Mat4d::Identity();
  for (size_t r = 0; r < j.size(); ++r) {
    if (!j[r].is_array() || j[r].size() != 4) bad(fmt::format("must be a 4x4 array of rows (row {} is not 4 numbers)", r));
    for (size_t c = 0; c < 4; ++c) {
      if (!j[r][c].is_number()) bad(fmt::format("must be a 4x4 array of numbers, got {} at [{}][{}]", j[r][c].type_name(), r, c));
      m(static_cast<int>(r), static_cast<int>(c)) = j[r][c].get<double>();
    }
  }
  if (!m.allFinite()) bad("holds NaN or infinite values (not finite)");
  const double far = m.block<3, 1>(0, 3).cwiseAbs().maxCoeff();
  if (far > kMaxWorldCoordinate)
    bad(fmt::format("places the sensor {:.3g} m from the origin, {}", far, beyond_world()));
  // The most specific reason first, so the message says what is wrong with the matrix.
  constexpr double tol = 1e-3;
  const Mat3d r = m.block<3, 3>(0, 0);
  if (std::abs(m(3, 0)) > tol || std::abs(m(3, 1)) > tol || std::abs(m(3, 2)) > tol || std::abs(m(3, 3) - 1) > tol)
    bad(fmt::format("last row must be 0 0 0 1, got {} {} {} {}", m(3, 0), m(3, 1), m(3, 2), m(3, 3)));
  const double det = r.determinant();
  if (std::abs(det) < 1e-9) bad("is singular (its rotation part has determinant 0)");
  // Axes not perpendicular (whatever their lengths) is a shear; perpendicular but not of unit
  // length is a scale.
  const Vec3d lengths = r.colwise().norm();
  const Mat3d unit_axes = r * lengths.cwiseInverse().asDiagonal();
  if ((unit_axes.transpose() * unit_axes - Mat3d::Identity()).cwiseAbs().maxCoeff() > tol)
    bad("is sheared (axes not perpendicular): not a rigid transform");
  if ((lengths.array() - 1).abs().maxCoeff() > tol)
    bad(fmt::format("is scaled (axis lengths {:.4g} {:.4g} {:.4g}, must be 1): not a rigid transform", lengths[0], lengths[1],
                    lengths[2]));
  if ((r.transpose() * r - Mat3d::Identity()).cwiseAbs().maxCoeff() > tol)
    bad("is not a rotation (axes not orthonormal): not a rigid transform");
  if (det < 0) bad("is a reflection (determinant -1), not a rotation: not a rigid transform");
  TEXEL_CHECK(is_rigid(m, tol), "matrix checks disagree with is_rigid");
  // Re-orthonormalise the rotation so small rounding in files does not accumulate.
  Eigen::JacobiSVD<Mat3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3d ortho = svd.matrixU() * svd.matrixV().transpose();
  if ((ortho - r).cwiseAbs().maxCoeff() > 1e-6) m.block<3, 3>(0, 0) = ortho;
  m.row(3) << 0, 0, 0, 1;
  return m;
}

// Whether a path's last dot starts an extension (else the dot is part of the name, as in TUM's
// timestamps "1305031102.175304"): one with a letter in it.
bool has_file_extension(const fs::path& p) {
  const std::string ext = p.extension().string();
  return std::any_of(ext.begin(), ext.end(), [](unsigned char c) { return std::isalpha(c) != 0; });
}

// A frame's name: its file's stem, or the whole name when its dot starts no extension (a
// timestamp), so 1305031102.175304 and 1305031102.211214 stay two names.
std::string frame_name(const std::string& rel) {
  const fs::path p(rel);
  return (has_file_extension(p) ? p.stem() : p.filename()).string();
}

// A path that names no file and has no extension gets `.png` (FORMAT.md). When neither exists the
// error names both, unless `may_be_absent` (the caller says what is missing).
fs::path resolve(const fs::path& base, const std::string& rel, const Keys& k, const char* key, bool may_be_absent = false) {
  if (rel.empty()) k.bad(fmt::format("'{}' is empty", key));
  fs::path p = fs::path(rel).is_absolute() ? fs::path(rel) : base / fs::path(rel);
  std::error_code ec;
  if (fs::exists(fs::symlink_status(p, ec)) || has_file_extension(p)) return p;  // the reader names what is wrong
  fs::path with_png = p;
  with_png += ".png";
  if (fs::exists(fs::symlink_status(with_png, ec))) return with_png;
  if (!may_be_absent)
    fail(p, fmt::format("file not found (tried {} and {})", p.filename().string(), with_png.filename().string()));
  return p;
}

// One spelling per file ("./images/a.png", "images//a.png" and a link to it are one file).
std::string same_file_key(const fs::path& p) {
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(p, ec);
  return (ec ? p.lexically_normal() : c).string();
}

// A mask that names the frame's own colour or depth image is a slip (every pixel of a photo would
// count as valid), not a mask.
void check_mask_file(const fs::path& mask, const fs::path& color, const fs::path& depth) {
  const std::string m = same_file_key(mask);
  if (!color.empty() && m == same_file_key(color)) fail(mask, "mask_path names the frame's colour image (file_path)");
  if (!depth.empty() && m == same_file_key(depth)) fail(mask, "mask_path names the frame's depth image (depth_file_path)");
}

// An OpenCV distortion coefficient (0 when not given), within importer::kMaxDistortion.
double distortion_coefficient(const Keys& k, const char* key) {
  constexpr double kMaxDistortion = importer::kMaxDistortion;
  const double v = k.number(key).value_or(0);
  if (!(std::abs(v) <= kMaxDistortion))
    k.bad(fmt::format("'{}' {} is implausible for a lens distortion coefficient (|{}| must be at most {})", key, v, key,
                      kMaxDistortion));
  return v;
}

// Pinhole intrinsics from the keys, for an image of img_w x img_h pixels (the file `image`);
// without an image (img_w = 0) the size comes from 'w' and 'h'.
Intrinsics color_intrinsics(const Keys& k, int img_w, int img_h, const fs::path& image = {}) {
  Intrinsics in;
  const auto w = k.size("w"), h = k.size("h");
  if (img_w > 0 && ((w && *w != img_w) || (h && *h != img_h)))
    k.bad(fmt::format("'w' x 'h' is {}x{} but {} is {}x{}", w.value_or(img_w), h.value_or(img_h), image.filename().string(),
                      img_w, img_h));
  in.w = img_w > 0 ? img_w : w.value_or(0);
  in.h = img_h > 0 ? img_h : h.value_or(0);
  if (in.w <= 0 || in.h <= 0) k.bad("image size unknown (give 'w' and 'h')");
  const json* level = k.focal_level();
  if (!level) k.bad("missing camera intrinsics (give 'fl_x' or 'camera_angle_x')");
  const json none = json::object();
  const Keys c{*level, none, nullptr, k.file, k.where};
  in.cx = in.w / 2.0;  // camera_angle_x: the centre (FORMAT.md)
  in.cy = in.h / 2.0;
  std::string angles;  // the angles a focal length came from, to name in a refusal
  if (auto fx = c.number("fl_x")) {
    in.fx = *fx;
    // fl_y from the nearest level up to the one that gives fl_x: a frame's own fl_y with an
    // inherited fl_x, as its own cx and cy; a frame's own fl_x alone stays square.
    std::optional<double> fy;
    for (const json* l : {&k.frame, &k.top, k.fallback}) {
      if (!l) continue;
      if ((fy = Keys{*l, none, nullptr, k.file, k.where}.number("fl_y")) || l == level) break;
    }
    in.fy = fy.value_or(*fx);
    // The centre key by key: a frame may give its own focal length and share the top level's centre.
    in.cx = k.number("cx").value_or(in.cx);
    in.cy = k.number("cy").value_or(in.cy);
  } else if (auto a = c.number("camera_angle_x")) {
    if (!(*a > 0 && *a < M_PI)) k.bad(fmt::format("'camera_angle_x' must be in (0, pi), got {}", *a));
    in.fx = in.fy = in.w / (2 * std::tan(*a / 2));
    angles = fmt::format("'camera_angle_x' {:.9g}", *a);
    if (auto ay = c.number("camera_angle_y")) {
      if (!(*ay > 0 && *ay < M_PI)) k.bad(fmt::format("'camera_angle_y' must be in (0, pi), got {}", *ay));
      in.fy = in.h / (2 * std::tan(*ay / 2));
      angles += fmt::format(", 'camera_angle_y' {:.9g}", *ay);
    }
  }
  if (!(in.fx > 0) || !(in.fy > 0)) k.bad(fmt::format("focal length must be > 0 (fl_x {}, fl_y {})", in.fx, in.fy));
  // A focal length from an angle is named by the angle the file gives (one a hair under pi makes
  // fl_x 1e-7).
  if (const std::string why = implausible_intrinsics(in); !why.empty())
    k.bad(angles.empty() ? why : fmt::format("{} (radians): {}", angles, why));
  const std::string model = k.string("camera_model").value_or("PINHOLE");
  if (model == "OPENCV") {
    in.distortion.k1 = distortion_coefficient(k, "k1");
    in.distortion.k2 = distortion_coefficient(k, "k2");
    in.distortion.k3 = distortion_coefficient(k, "k3");
    in.distortion.k4 = distortion_coefficient(k, "k4");
    in.distortion.p1 = distortion_coefficient(k, "p1");
    in.distortion.p2 = distortion_coefficient(k, "p2");
  } else if (model != "PINHOLE") {
    k.bad(fmt::format("unsupported camera_model '{}' (PINHOLE or OPENCV)", model));
  } else {
    // Coefficients under PINHOLE are ignored (nerfstudio's rule); a file that means a lens but
    // forgot the model would otherwise render as a pinhole without a word.
    // Once per file: every frame inherits the top level's keys.
    static std::mutex mutex;
    static std::set<std::string> warned;
    for (const char* key : {"k1", "k2", "k3", "k4", "p1", "p2"})
      if (const json* v = k.find(key); v && v->is_number() && v->get<double>() != 0) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (warned.insert(fs::absolute(k.file).lexically_normal().string()).second)
          spdlog::warn("{}: '{}' is given but camera_model is not OPENCV: the distortion is ignored (set "
                       "camera_model \"OPENCV\" to apply it)", k.file.string(), key);
        break;
      }
  }
  return in;
}

RangeNoise range_noise(const Keys& k) {
  RangeNoise n;
  if (const json* j = k.find("range_noise")) {
    if (!j->is_object()) k.bad("'range_noise' must be an object {sigma0, sigma1}");
    auto get = [&](const char* key, double def) {
      if (!j->contains(key)) return def;
      const json& v = j->at(key);
      // Bounded so that sigma^2 and the ranges' tolerances stay finite: 100 m of noise at 1 m, or
      // 100 m per m^2, is no sensor's (a value like 1e300 overflowed to NaN in register).
      if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0 || v.get<double>() > 100)
        k.bad(fmt::format("'range_noise.{}' must be a number in [0, 100] ({}), got {}", key,
                          key == std::string_view("sigma0") ? "metres" : "metres per m^2", v.dump()));
      return v.get<double>();
    };
    n.sigma0 = get("sigma0", n.sigma0);
    n.sigma1 = get("sigma1", n.sigma1);
  }
  return n;
}

void load_depth_into(TexelImage& s, const Keys& k, const fs::path& base) {
  const auto rel = k.string("depth_file_path");
  if (!rel) k.bad("missing 'depth_file_path'");
  s.depth_path = resolve(base, *rel, k, "depth_file_path");
  const std::string model = k.string("depth_model").value_or("pinhole");
  if (model != "pinhole" && model != "spherical" && model != "xyz")
    k.bad(fmt::format("unknown depth_model '{}' (pinhole, spherical or xyz)", model));
  const std::string type = k.string("depth_type").value_or("z");
  if (type != "z" && type != "range") k.bad(fmt::format("unknown depth_type '{}' (z or range)", type));
  const auto scale = k.number("depth_unit_scale_factor");
  if (scale && !(*scale > 0)) k.bad(fmt::format("'depth_unit_scale_factor' must be > 0, got {}", *scale));
  const json* dk = k.find("depth_intrinsics");
  if (dk && !dk->is_object()) k.bad("'depth_intrinsics' must be an object");
  const json empty = json::object();
  Keys dkeys{dk ? *dk : empty, empty, nullptr, k.file, k.where + (k.where.empty() ? "" : " ") + "depth_intrinsics"};

  if (model == "xyz") {
    DepthImage d = load_depth(s.depth_path, scale, 3);
    s.no_returns_reason = d.void_reason;
    s.grid.model = DepthModel::Xyz;
    s.grid.w = d.values.w;
    s.grid.h = d.values.h;
    s.source_depth_type = DepthType::Range;
    s.range.assign(static_cast<size_t>(d.values.w) * d.values.h, 0.0f);
    s.xyz_rays.assign(s.range.size(), Vec3f::Zero());
    for (size_t i = 0; i < s.range.size(); ++i) {
      const Vec3f p(d.values.data[3 * i], d.values.data[3 * i + 1], d.values.data[3 * i + 2]);
      const float r = p.allFinite() ? p.norm() : 0.0f;
      if (r > 0) {
        s.range[i] = r;
        s.xyz_rays[i] = p / r;
      }
    }
  } else {
    DepthImage d = load_depth(s.depth_path, scale, 1);
    s.no_returns_reason = d.void_reason;
    if (model == "spherical") {
      s.grid.model = DepthModel::Spherical;
      s.grid.w = d.values.w;
      s.grid.h = d.values.h;
      if (!dk) k.bad("depth_model 'spherical' needs 'depth_intrinsics' with az_min, az_max, el_min, el_max");
      for (const char* key : {"az_min", "az_max", "el_min", "el_max"})
        if (!dkeys.number(key)) dkeys.bad(fmt::format("missing '{}'", key));
      s.grid.sphere = {*dkeys.number("az_min"), *dkeys.number("az_max"), *dkeys.number("el_min"), *dkeys.number("el_max")};
      if (!(s.grid.sphere.az_max > s.grid.sphere.az_min) || !(s.grid.sphere.el_max > s.grid.sphere.el_min))
        dkeys.bad("needs az_max > az_min and el_max > el_min");
      // Radians: a grid spans at most one turn in azimuth and pole to pole in elevation.
      if (s.grid.sphere.az_max - s.grid.sphere.az_min > 2 * M_PI + 1e-6 || s.grid.sphere.el_max - s.grid.sphere.el_min > M_PI + 1e-6)
        dkeys.bad(fmt::format("spans {:.4g} rad in azimuth and {:.4g} rad in elevation: at most 2 pi and pi (radians)",
                              s.grid.sphere.az_max - s.grid.sphere.az_min, s.grid.sphere.el_max - s.grid.sphere.el_min));
      s.source_depth_type = DepthType::Range;
      s.range = std::move(d.values.data);
    } else if (model == "pinhole") {
      Intrinsics dkn;
      if (dk) {
        dkn = color_intrinsics(dkeys, d.values.w, d.values.h, s.depth_path);
      } else {
        dkn = coaxial_depth_intrinsics(s, d.values.w, d.values.h);  // co-axial by FORMAT.md
      }
      fill_pinhole_scan(s, d.values, type == "z" ? DepthType::Z : DepthType::Range, dkn);
    }
  }
  if (k.find("mask_path")) {  // per frame, or one for every scan at the top level
    const auto mrel = k.string("mask_path");
    const fs::path mp = resolve(base, *mrel, k, "mask_path");
    s.mask_path = mp;
    check_mask_file(mp, s.color_path, s.depth_path);
    const ImageU8 mask = load_mask(mp);
    const bool depth_size = mask.w == s.grid.w && mask.h == s.grid.h;
    const bool color_size = mask.w == s.color.w && mask.h == s.color.h;
    if (!depth_size && !color_size)
      fail(mp, fmt::format("mask is {}x{}, neither the depth ({}x{}) nor the colour size", mask.w, mask.h, s.grid.w, s.grid.h));
    for (int v = 0; v < s.grid.h; ++v)
      for (int u = 0; u < s.grid.w; ++u) {
        const int mu = depth_size ? u : u * mask.w / s.grid.w, mv = depth_size ? v : v * mask.h / s.grid.h;
        if (mask.at(mu, mv) == 0) s.range[s.index(u, v)] = 0.0f;
      }
  }
  s.finalize();
}

// Keys given at the top level are checked even where every frame overrides them: a wrong value
// there is a mistake in the file all the same.
void check_top_level(const Keys& k) {
  for (const char* key : {"fl_x", "fl_y", "cx", "cy", "camera_angle_x", "camera_angle_y"}) (void)k.number(key);
  for (const char* key : {"k1", "k2", "k3", "k4", "p1", "p2"}) (void)distortion_coefficient(k, key);
  (void)k.size("w");
  (void)k.size("h");
  if (const auto m = k.string("camera_model"); m && *m != "PINHOLE" && *m != "OPENCV")
    k.bad(fmt::format("unsupported camera_model '{}' (PINHOLE or OPENCV)", *m));
  if (const auto m = k.string("depth_model"); m && *m != "pinhole" && *m != "spherical" && *m != "xyz")
    k.bad(fmt::format("unknown depth_model '{}' (pinhole, spherical or xyz)", *m));
  if (const auto t = k.string("depth_type"); t && *t != "z" && *t != "range")
    k.bad(fmt::format("unknown depth_type '{}' (z or range)", *t));
  if (const auto scale = k.number("depth_unit_scale_factor"); scale && !(*scale > 0))
    k.bad(fmt::format("'depth_unit_scale_factor' must be > 0, got {}", *scale));
  if (const json* dk = k.find("depth_intrinsics"); dk && !dk->is_object()) k.bad("'depth_intrinsics' must be an object");
  (void)range_noise(k);
  if (const json* d2c = k.find("depth_to_color")) (void)parse_matrix(*d2c, k, "depth_to_color");
}

// The scans' colour camera as intrinsics keys, when every scan has the same one (else null):
// ground-truth views that give no intrinsics of their own were taken with it.
json shared_camera(const TexelModel& model) {
  if (model.scans.empty()) return nullptr;
  const Intrinsics& a = model.scans.front().color_intrinsics;
  for (const TexelImage& s : model.scans) {
    if (!(s.color_intrinsics == a)) return nullptr;
  }
  json j = json::object();
  put_intrinsics(j, a);
  return j;
}

const json& frames_of(const json& j, const fs::path& file) {
  if (!j.contains("frames")) fail(file, "missing 'frames'");
  if (!j.at("frames").is_array()) fail(file, "'frames' must be an array");
  return j.at("frames");
}

fs::path find_scans_json(const fs::path& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return path;
  // The entries, not what they point to: a broken one is named by its reader.
  const bool main = fs::exists(fs::symlink_status(path / "transforms.json", ec));
  const bool train = fs::exists(fs::symlink_status(path / "transforms_train.json", ec));
  if (main && train) spdlog::warn("{}: both transforms.json and transforms_train.json; reading transforms.json", path.string());
  if (main) return path / "transforms.json";
  if (train) return path / "transforms_train.json";
  fail(path, "no transforms.json");
}

}  // namespace

bool detect_native(const fs::path& dir) {
  std::error_code ec;
  // The entry, not what it points to: a dangling link or a link loop named transforms.json is a
  // native dataset whose file cannot be read (and says so), not "no dataset found".
  return fs::exists(fs::symlink_status(dir / "transforms.json", ec)) ||
         fs::exists(fs::symlink_status(dir / "transforms_train.json", ec));
}

TexelModel load_native(const fs::path& path, const LoadOptions& opts) {
  const fs::path file = find_scans_json(path);
  const fs::path base = file.parent_path();
  const json top = parse_json_file(file);
  const json& frames = frames_of(top, file);
  if (frames.empty()) fail(file, "no frames ('frames' is empty): a dataset needs at least one scan");
  spdlog::info("{}: {} frames", file.string(), frames.size());
  TexelModel model;
  model.root = base;
  for (auto it = top.begin(); it != top.end(); ++it)
    if (it.key() != "frames" && !kFrameKeys.count(it.key())) model.metadata[it.key()] = it.value();
  check_top_level(Keys{json::object(), top, nullptr, file, "top level"});
  model.scans.reserve(frames.size());
  std::map<std::pair<std::string, std::string>, size_t> seen;  // (colour, depth) file -> first frame
  for (size_t i = 0; i < frames.size(); ++i) {
    const json& f = frames[i];
    if (!f.is_object()) fail(file, fmt::format("frame {}: must be an object", i));
    Keys k{f, top, nullptr, file, fmt::format("frame {}", i)};
    const auto rel = k.string("file_path");
    if (!rel) k.bad("missing 'file_path'");
    k.where = fmt::format("frame {} ({})", i, *rel);
    if (!f.contains("transform_matrix")) k.bad("missing 'transform_matrix'");
    // The same colour and depth files as an earlier frame is a slip (and would double the work
    // of everything after): refused, whatever the poses say.
    if (const auto drel = k.string("depth_file_path")) {
      const auto key = std::make_pair(same_file_key(resolve(base, *rel, k, "file_path")),
                                      same_file_key(resolve(base, *drel, k, "depth_file_path")));
      if (const auto [it, fresh] = seen.emplace(key, i); !fresh)
        failf(file, "frame {} repeats frame {} ({}): the same colour and depth files", i, it->second, *rel);
    }
    TexelImage s;
    s.name = frame_name(*rel);
    s.world_from_color = parse_matrix(f.at("transform_matrix"), k, "transform_matrix");
    s.color_path = resolve(base, *rel, k, "file_path");
    // A size that disagrees with 'w' x 'h' is refused from the header, before a decode that could
    // take gigabytes (a 12000x12000 image for a 160x120 camera).
    if (k.size("w") || k.size("h")) {
      const ImageHeader hd = probe_image_file(s.color_path);
      (void)color_intrinsics(k, static_cast<int>(hd.w), static_cast<int>(hd.h), s.color_path);
    }
    s.color = load_color(s.color_path);
    s.color_intrinsics = color_intrinsics(k, s.color.w, s.color.h, s.color_path);
    if (const json* d2c = k.find("depth_to_color")) s.color_from_depth = parse_matrix(*d2c, k, "depth_to_color");
    s.noise = range_noise(k);
    if (f.contains("texel_color_placeholder")) {
      if (!f["texel_color_placeholder"].is_boolean()) k.bad("'texel_color_placeholder' must be true or false");
      s.color_placeholder = f["texel_color_placeholder"].get<bool>();
    }
    for (auto e = f.begin(); e != f.end(); ++e)
      if (!kFrameKeys.count(e.key())) s.extra[e.key()] = e.value();
    load_depth_into(s, k, base);
    spdlog::debug("frame {}: {} ({}x{} colour, {}x{} depth, {} returns)", i, s.name, s.color.w, s.color.h, s.grid.w, s.grid.h,
                  s.valid_count());
    model.scans.push_back(std::move(s));
  }

  const fs::path test_file = base / "transforms_test.json";
  // A broken symbolic link is there and gives its error (read_file), not "no test views".
  if (opts.load_test_views && importer::present(test_file)) {
    const json ttop = parse_json_file(test_file);
    const json& tframes = frames_of(ttop, test_file);
    spdlog::info("{}: {} test views", test_file.string(), tframes.size());
    check_top_level(Keys{json::object(), ttop, nullptr, test_file, "top level"});
    json test_metadata = json::object();
    for (auto it = ttop.begin(); it != ttop.end(); ++it)
      if (it.key() != "frames" && !kFrameKeys.count(it.key())) test_metadata[it.key()] = it.value();
    if (!test_metadata.empty()) model.metadata[kTestMetadataKey] = std::move(test_metadata);
    // Keys a view does not give fall back on the test file's top level, then transforms.json's;
    // a view without any intrinsics takes the scans' camera when all scans share one.
    json scans_top = json::object();
    for (auto it = top.begin(); it != top.end(); ++it)
      if (it.key() != "frames") scans_top[it.key()] = it.value();
    json with_camera = scans_top;
    const json camera = shared_camera(model);
    if (camera.is_object())
      for (auto it = camera.begin(); it != camera.end(); ++it)
        if (!with_camera.contains(it.key())) with_camera[it.key()] = it.value();
    std::map<std::string, size_t> seen_views;
    // Keys that describe a scan's range sensor mean nothing for a ground-truth view (its depth
    // file is z or range at its image's size): said once per key, not dropped in silence.
    std::set<std::string> ignored;
    const auto note_ignored = [&](const json& level) {
      for (const char* key : {"depth_model", "depth_intrinsics", "depth_to_color", "range_noise"})
        if (level.contains(key)) ignored.insert(key);
    };
    note_ignored(ttop);
    for (const json& f : tframes)
      if (f.is_object()) note_ignored(f);
    for (const std::string& key : ignored)
      spdlog::warn("{}: '{}' describes a scan's range sensor and is ignored for test views (their depth file is z or "
                   "range at the image's size)", test_file.string(), key);
    for (size_t i = 0; i < tframes.size(); ++i) {
      const json& f = tframes[i];
      if (!f.is_object()) fail(test_file, fmt::format("frame {}: must be an object", i));
      Keys k{f, ttop, &scans_top, test_file, fmt::format("frame {}", i)};
      const auto rel = k.string("file_path");
      if (!rel) k.bad("missing 'file_path'");
      k.where = fmt::format("frame {} ({})", i, *rel);
      if (!k.find("fl_x") && !k.find("camera_angle_x") && camera.is_object()) {
        spdlog::debug("{}: {}: no intrinsics; using the scans' shared camera", test_file.string(), k.where);
        k.fallback = &with_camera;
      }
      if (!f.contains("transform_matrix")) k.bad("missing 'transform_matrix'");
      CameraView v;
      v.name = frame_name(*rel);
      v.world_from_camera = parse_matrix(f.at("transform_matrix"), k, "transform_matrix");
      v.color_path = resolve(base, *rel, k, "file_path");
      // A view listed twice would count twice in every mean of the report.
      if (const auto [it, fresh] = seen_views.emplace(same_file_key(v.color_path), i); !fresh)
        failf(test_file, "frame {} repeats frame {} ({}): the same ground-truth image", i, it->second, *rel);
      // Ground truth is decoded only when evaluated; here the headers are checked (size limits,
      // truncation, format, bit depth, channels) so a broken file is reported now.
      const ImageHeader hd = probe_color_file(v.color_path);
      // Intrinsics come as a set from the nearest level that defines a camera: a view giving its
      // own camera_angle_x (w and h from its image) must not take transforms.json's w and h.
      Keys ik = k;
      for (const json* level : {&f, &ttop})
        if (Keys::gives_focal(*level)) ik.fallback = nullptr;
      v.intrinsics = color_intrinsics(ik, static_cast<int>(hd.w), static_cast<int>(hd.h), v.color_path);
      // The ground truth's own files: their keys come from this file only, not from the scans'
      // transforms.json (whose depth unit is the scans' sensor's, not the truth's).
      Keys own = k;
      own.fallback = nullptr;
      if (const auto drel = k.string("depth_file_path")) {
        v.depth_path = resolve(base, *drel, k, "depth_file_path");
        const ImageHeader dh = probe_depth_file(v.depth_path, 1);
        if (dh.w != hd.w || dh.h != hd.h)
          fail(v.depth_path, fmt::format("ground-truth depth is {}x{} but {} is {}x{}", dh.w, dh.h,
                                         v.color_path.filename().string(), hd.w, hd.h));
        const auto scale = own.number("depth_unit_scale_factor");
        if (scale && !(*scale > 0)) k.bad(fmt::format("'depth_unit_scale_factor' must be > 0, got {}", *scale));
        v.depth_scale = scale.value_or(dh.is_float ? 1.0 : 0.001);
        const std::string type = own.string("depth_type").value_or("z");
        if (type != "z" && type != "range") k.bad(fmt::format("unknown depth_type '{}' (z or range)", type));
        v.depth_type = type == "z" ? DepthType::Z : DepthType::Range;
      }
      // A test view's mask limits what eval compares (with the image's alpha); checked now, read
      // when evaluated. Not the scans' top-level mask: that one is not the view's.
      if (own.find("mask_path")) {  // per view, or one for every view at this file's top level
        const auto mrel = own.string("mask_path");
        v.mask_path = resolve(base, *mrel, k, "mask_path");
        check_mask_file(v.mask_path, v.color_path, v.depth_path);
        const ImageHeader mh = probe_image_file(v.mask_path);
        if (mh.w != hd.w || mh.h != hd.h)
          fail(v.mask_path, fmt::format("mask is {}x{} but {} is {}x{}", mh.w, mh.h, v.color_path.filename().string(), hd.w, hd.h));
      }
      for (auto e = f.begin(); e != f.end(); ++e)
        if (!kFrameKeys.count(e.key())) v.extra[e.key()] = e.value();
      model.test_views.push_back(std::move(v));
    }
  }
  return model;
}

namespace {

std::string safe_name(const std::string& name) {
  std::string s;
  for (char c : name) s += (c == '/' || c == '\\' || c == '\0') ? '_' : c;
  return s.empty() ? "scan" : s;
}

void copy_file_to(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) fail(from, "cannot copy to " + to.string() + ": " + ec.message());
}

// `texel synth`'s true_poses.json (the poses before --pose-error) goes along with its scans, its
// file paths renamed as the scans are, so `register` can still check against it; a file that
// does not name the model's scans in order is left behind with a warning.
void carry_true_poses(const TexelModel& model, const std::vector<std::string>& names, const fs::path& root) {
  const fs::path file = model.root / "true_poses.json";
  std::error_code ec;
  if (model.root.empty() || !fs::is_regular_file(file, ec)) return;
  try {
    json j = load_true_poses(file, model);
    json& frames = j.at("frames");
    for (size_t k = 0; k < frames.size(); ++k) frames[k]["file_path"] = "images/" + names[k] + ".png";
    write_file_atomic(root / "true_poses.json", dataset_json_text(j, root / "true_poses.json"));
  } catch (const std::exception& e) {
    spdlog::warn("{}: not carried to the output ({})", file.string(), e.what());
  }
}

}  // namespace

json load_true_poses(const fs::path& file, const TexelModel& model) {
  json j = parse_json_file(file);
  // Plain messages, not the JSON library's (its exception text names no key the user wrote).
  if (!j.is_object() || !j.contains("frames") || !j["frames"].is_array()) throw std::runtime_error("no \"frames\" array");
  const json& frames = j["frames"];
  if (frames.size() != model.scans.size()) throw std::runtime_error("a different number of frames");
  for (size_t k = 0; k < frames.size(); ++k) {
    const json& f = frames[k];
    if (!f.is_object() || !f.contains("file_path") || !f["file_path"].is_string())
      throw std::runtime_error(fmt::format("frame {} has no file_path", k));
    if (fs::path(f["file_path"].get<std::string>()).stem().string() != model.scans[k].name)
      throw std::runtime_error(fmt::format("frame {} is not scan {}", k, model.scans[k].name));
  }
  return j;
}

std::vector<Mat4d> load_true_pose_matrices(const fs::path& file, const TexelModel& model) {
  const json j = load_true_poses(file, model);
  const json none = json::object();
  std::vector<Mat4d> poses;
  for (size_t k = 0; k < j["frames"].size(); ++k) {
    const json& f = j["frames"][k];
    const Keys keys{f, none, nullptr, file, fmt::format("frame {}", k)};
    if (!f.contains("transform_matrix_true")) keys.bad("missing 'transform_matrix_true'");
    poses.push_back(parse_matrix(f["transform_matrix_true"], keys, "transform_matrix_true"));
  }
  return poses;
}

void write_native_dataset(const TexelModel& model, const fs::path& out, const std::function<void()>& before_commit) {
  check_output_folder_not_input(model, out);
  AtomicDir dir(out);
  const fs::path root = dir.path();
  fs::create_directories(root / "images");
  fs::create_directories(root / "depth");
  json top = model.metadata;
  const json test_top = top.contains(kTestMetadataKey) ? top.at(kTestMetadataKey) : json::object();
  top.erase(kTestMetadataKey);
  top["texel_version"] = TEXEL_VERSION;
  top["frames"] = json::array();
  std::set<std::string> used;
  auto unique = [&](std::string n) {
    n = safe_name(n);
    std::string u = n;
    for (int k = 1; used.count(u); ++k) u = fmt::format("{}_{}", n, k);
    used.insert(u);
    return u;
  };
  Progress progress("convert", model.scans.size());
  std::vector<std::string> names;
  for (const TexelImage& s : model.scans) {
    const std::string name = unique(s.name);
    names.push_back(name);
    json f = s.extra;
    f["file_path"] = "images/" + name + ".png";
    f["depth_file_path"] = "depth/" + name + ".exr";
    f["transform_matrix"] = matrix_to_json(s.world_from_color);
    put_intrinsics(f, s.color_intrinsics);
    f["depth_unit_scale_factor"] = 1.0;
    f["depth_model"] = to_string(s.grid.model);
    if (!s.color_from_depth.isIdentity(0)) f["depth_to_color"] = matrix_to_json(s.color_from_depth);
    f["range_noise"] = {{"sigma0", s.noise.sigma0}, {"sigma1", s.noise.sigma1}};
    if (s.color_placeholder) f["texel_color_placeholder"] = true;
    save_png(root / "images" / (name + ".png"), s.color);
    if (s.grid.model == DepthModel::Xyz) {
      ImageF d(s.grid.w, s.grid.h, 3, std::numeric_limits<float>::quiet_NaN());
      for (int v = 0; v < s.grid.h; ++v)
        for (int u = 0; u < s.grid.w; ++u)
          if (s.valid(u, v)) {
            const Vec3d p = s.point_sensor(u, v);
            for (int c = 0; c < 3; ++c) d.at(u, v, c) = static_cast<float>(p[c]);
          }
      save_exr(root / "depth" / (name + ".exr"), d);
    } else {
      ImageF d(s.grid.w, s.grid.h, 1, 0.0f);
      const bool z = s.grid.model == DepthModel::Pinhole && s.source_depth_type == DepthType::Z;
      for (int v = 0; v < s.grid.h; ++v)
        for (int u = 0; u < s.grid.w; ++u) {
          const float r = s.range[s.index(u, v)];
          if (!is_return(r)) continue;
          d.at(u, v) = z ? static_cast<float>(range_to_z(s.grid.pinhole, u, v, r)) : r;
        }
      save_exr(root / "depth" / (name + ".exr"), d);
      f["depth_type"] = z ? "z" : "range";
      if (s.grid.model == DepthModel::Pinhole) {
        json dk;
        put_intrinsics(dk, s.grid.pinhole);
        f["depth_intrinsics"] = dk;
      } else {
        f["depth_intrinsics"] = {{"az_min", s.grid.sphere.az_min}, {"az_max", s.grid.sphere.az_max},
                                 {"el_min", s.grid.sphere.el_min}, {"el_max", s.grid.sphere.el_max}};
      }
    }
    top["frames"].push_back(f);
    progress.step();
  }
  write_file_atomic(root / "transforms.json", dataset_json_text(top, root / "transforms.json"));
  carry_true_poses(model, names, root);

  if (!model.test_views.empty()) {
    fs::create_directories(root / "images_test");
    json tt = test_top.is_object() ? test_top : json::object();
    tt["frames"] = json::array();
    // Images and masks share images_test/: one set of names, so a view's mask ("x_mask") and a
    // view named x_mask never write the same file.
    std::set<std::string> tused;
    auto tunique = [&](const std::string& n) {
      std::string u = n;
      for (int k = 1; tused.count(u); ++k) u = fmt::format("{}_{}", n, k);
      tused.insert(u);
      return u;
    };
    for (const CameraView& v : model.test_views) {
      const std::string name = tunique(safe_name(v.name));
      json f = v.extra;
      const std::string cext = v.color_path.extension().string();
      f["file_path"] = "images_test/" + name + cext;
      copy_file_to(v.color_path, root / "images_test" / (name + cext));
      if (!v.depth_path.empty()) {
        fs::create_directories(root / "depth_test");
        const std::string dext = v.depth_path.extension().string();
        f["depth_file_path"] = "depth_test/" + name + dext;
        copy_file_to(v.depth_path, root / "depth_test" / (name + dext));
        f["depth_unit_scale_factor"] = v.depth_scale;
        f["depth_type"] = to_string(v.depth_type);
      }
      if (!v.mask_path.empty()) {
        const std::string mext = v.mask_path.extension().string(), mname = tunique(name + "_mask");
        f["mask_path"] = "images_test/" + mname + mext;
        copy_file_to(v.mask_path, root / "images_test" / (mname + mext));
      }
      f["transform_matrix"] = matrix_to_json(v.world_from_camera);
      put_intrinsics(f, v.intrinsics);
      tt["frames"].push_back(f);
    }
    write_file_atomic(root / "transforms_test.json", dataset_json_text(tt, root / "transforms_test.json"));
  }
  if (before_commit) before_commit();
  dir.commit();
}

CameraView load_camera_json(const fs::path& file, int width, int height) {
  const json f = parse_json_file(file);
  const json empty = json::object();
  Keys k{f, empty, nullptr, file, ""};
  if (!f.contains("transform_matrix")) k.bad("missing 'transform_matrix'");
  CameraView v;
  v.name = file.stem().string();
  v.world_from_camera = parse_matrix(f.at("transform_matrix"), k, "transform_matrix");
  // The camera's size, in this order: 'w' and 'h'; else the image 'file_path' names (as for a
  // dataset frame, FORMAT.md); else the render size. The image is opened only when the size must
  // come from it: a frame copied out of transforms_test.json keeps its relative file_path, which
  // names no file where the camera file now is.
  const auto w = k.size("w"), h = k.size("h");
  const auto rel = k.string("file_path");
  if (rel) v.color_path = resolve(file.parent_path(), *rel, k, "file_path", /*may_be_absent=*/true);
  int img_w = 0, img_h = 0;
  if (w && h) {
    // The keys give the size (and color_intrinsics takes it from them).
  } else if (rel) {
    const std::string why = fmt::format("no 'w' and 'h', so the size comes from file_path's image, {}: ",
                                        v.color_path.string());
    std::error_code ec;
    if (!fs::exists(v.color_path, ec)) k.bad(why + "file not found");
    ImageHeader hd;
    try {
      hd = probe_image_file(v.color_path);
    } catch (const Error& e) {
      std::string problem = e.what();  // "IMAGE: problem"
      if (const std::string prefix = v.color_path.string() + ": "; problem.starts_with(prefix))
        problem.erase(0, prefix.size());
      k.bad(why + problem);
    }
    img_w = static_cast<int>(hd.w);
    img_h = static_cast<int>(hd.h);
  } else if (!w && !h && width > 0 && height > 0) {
    // Nothing in the file fixes the size: the render's is the camera's, and camera_angle_x spans
    // its width (FORMAT.md's rule, with the render size for the image's).
    img_w = width;
    img_h = height;
  } else {
    k.bad(fmt::format("image size unknown: {}give 'w' and 'h', a 'file_path' image, or the render size (both --width "
                      "and --height)", w ? "'w' without 'h'; " : h ? "'h' without 'w'; " : ""));
  }
  v.intrinsics = color_intrinsics(k, img_w, img_h, v.color_path);
  return v;
}

json matrix_to_json(const Mat4d& m) {
  json rows = json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

namespace {
// The first string (a key or a value) in j that is not UTF-8, shown with U+FFFD for its bad bytes.
std::optional<std::string> first_non_utf8(const json& j) {
  auto bad = [](const std::string& s) -> std::optional<std::string> {
    try {
      (void)json(s).dump();
      return std::nullopt;
    } catch (const json::type_error&) {
      return json(s).dump(-1, ' ', false, json::error_handler_t::replace);
    }
  };
  if (j.is_string()) return bad(j.get_ref<const std::string&>());
  if (j.is_object())
    for (const auto& [key, value] : j.items()) {
      if (auto b = bad(key)) return b;
      if (auto b = first_non_utf8(value)) return b;
    }
  if (j.is_array())
    for (const json& e : j)
      if (auto b = first_non_utf8(e)) return b;
  return std::nullopt;
}
}  // namespace

std::string dataset_json_text(const json& j, const fs::path& file) {
  try {
    return j.dump(2);
  } catch (const json::type_error&) {  // only text that is not UTF-8 fails to dump; find which
    failf(file, "cannot be written: {} is not UTF-8 text, which JSON needs (rename that file or folder)",
          first_non_utf8(j).value_or("a string"));
  }
}

void put_intrinsics(json& f, const Intrinsics& k) {
  f["fl_x"] = k.fx;
  f["fl_y"] = k.fy;
  f["cx"] = k.cx;
  f["cy"] = k.cy;
  f["w"] = k.w;
  f["h"] = k.h;
  if (k.distortion.any()) {
    f["camera_model"] = "OPENCV";
    f["k1"] = k.distortion.k1;
    f["k2"] = k.distortion.k2;
    f["k3"] = k.distortion.k3;
    f["k4"] = k.distortion.k4;
    f["p1"] = k.distortion.p1;
    f["p2"] = k.distortion.p2;
  }
}

}  // namespace texel
