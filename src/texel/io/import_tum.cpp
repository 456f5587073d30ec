// TUM RGB-D benchmark layout: rgb.txt and depth.txt ("timestamp file" per line), groundtruth.txt
// ("timestamp tx ty tz qx qy qz qw": the colour camera's optical centre, camera-to-world, OpenCV
// axes), 16-bit depth PNGs at 5000 units per metre. Colour and depth are associated by nearest
// timestamp (pairs more than 0.02 s apart are refused, each image used once, as TUM's
// associate.py does); each pair takes the ground-truth pose nearest the colour timestamp.
// TUM folders carry no intrinsics: an optional camera.txt holds "fx fy cx cy [k1 k2 p1 p2 k3]"
// (OpenCV convention, as TUM publishes them); otherwise TUM's published values for the
// freiburg1/2/3 camera named in the folder (freiburg1 when none is named), for 640x480 and scaled
// to the image size. A colour image left without depth or pose is named in one warning.
#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "texel/core/error.h"
#include "texel/core/plural.h"
#include "texel/core/log.h"
#include "texel/io/image_io.h"
#include "texel/io/import_common.h"
#include "texel/io/importers.h"

namespace fs = std::filesystem;

namespace texel {

namespace {

using importer::TextRow;

constexpr double kMaxDt = 0.02;            // seconds between associated stamps
constexpr size_t kMaxCandidates = 64;      // depth stamps within kMaxDt of one colour stamp (1.6 kHz)
constexpr double kTumDepthScale = 1 / 5000.0;  // metres per depth unit

struct Stamped {
  double t;
  fs::path file;
  int line;
};

struct Pose {
  double t;
  Mat4d m;
  int line;
};

std::vector<Stamped> read_list(const fs::path& dir, const char* name) {
  const fs::path p = dir / name;
  std::vector<Stamped> out;
  std::map<std::pair<double, std::string>, int> seen;  // (stamp, file) -> the line that lists it
  for (const TextRow& r : importer::read_text_rows(p)) {
    const std::string at = p.string() + ":" + std::to_string(r.line);
    if (r.tokens.size() < 2) failf(at, "expected 'timestamp filename'");
    out.push_back({importer::parse_number(r.tokens[0], p, r.line, "timestamp"), dir / r.tokens[1], r.line});
    // A line given twice would pair one frame twice (or drop the copy unseen).
    if (const auto [it, fresh] = seen.emplace(std::make_pair(out.back().t, out.back().file.lexically_normal().string()), r.line);
        !fresh)
      failf(at, "repeats line {} ({} {})", it->second, r.tokens[0], r.tokens[1]);
  }
  std::stable_sort(out.begin(), out.end(), [](const Stamped& a, const Stamped& b) { return a.t < b.t; });
  return out;
}

std::vector<Pose> read_groundtruth(const fs::path& p) {
  std::vector<Pose> out;
  for (const TextRow& r : importer::read_text_rows(p)) {
    const auto v = importer::row_numbers(r, 0, 8, p, "'timestamp tx ty tz qx qy qz qw'");
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    // Files print 4 decimals, so a unit quaternion is off by at most ~1e-4.
    if (std::abs(q.norm() - 1) > 1e-3)
      failf(p.string() + ":" + std::to_string(r.line), "quaternion has norm {:.6f}, not 1 (not a rotation)", q.norm());
    Mat4d m = Mat4d::Identity();
    m.block<3, 3>(0, 0) = q.normalized().toRotationMatrix();
    m.block<3, 1>(0, 3) = Vec3d(v[1], v[2], v[3]);
    out.push_back({v[0], m, r.line});
  }
  std::stable_sort(out.begin(), out.end(), [](const Pose& a, const Pose& b) { return a.t < b.t; });
  return out;
}

// Greedy one-to-one association by smallest time difference (within kMaxDt), in colour order.
std::vector<std::pair<size_t, size_t>> associate(const std::vector<Stamped>& rgb, const std::vector<Stamped>& depth,
                                                 const fs::path& depth_list) {
  struct Cand {
    double dt;
    size_t i, j;
  };
  std::vector<Cand> cands;
  for (size_t i = 0; i < rgb.size(); ++i) {
    auto lo = std::lower_bound(depth.begin(), depth.end(), rgb[i].t - kMaxDt, [](const Stamped& s, double t) { return s.t < t; });
    const size_t before = cands.size();
    for (auto it = lo; it != depth.end() && it->t <= rgb[i].t + kMaxDt; ++it)
      cands.push_back({std::abs(it->t - rgb[i].t), i, static_cast<size_t>(it - depth.begin())});
    // Real streams run at tens of Hz: a few depth images lie within kMaxDt of a colour image.
    // Crowded stamps (all 0, say) would make the candidates grow with the square of the lists.
    if (cands.size() - before > kMaxCandidates)
      failf(depth_list,
            "{} depth images lie within {} s of colour image {} (rgb.txt line {}): the timestamps are not those of a "
            "camera's stream",
            cands.size() - before, kMaxDt, rgb[i].file.filename().string(), rgb[i].line);
  }
  std::stable_sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) { return a.dt < b.dt; });
  std::vector<bool> used_r(rgb.size()), used_d(depth.size());
  std::vector<std::pair<size_t, size_t>> pairs;
  for (const Cand& c : cands) {
    if (used_r[c.i] || used_d[c.j]) continue;
    used_r[c.i] = used_d[c.j] = true;
    pairs.emplace_back(c.i, c.j);
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

const Pose* nearest_pose(const std::vector<Pose>& gt, double t) {
  auto it = std::lower_bound(gt.begin(), gt.end(), t, [](const Pose& p, double x) { return p.t < x; });
  const Pose* best = nullptr;
  if (it != gt.end()) best = &*it;
  if (it != gt.begin() && (!best || t - std::prev(it)->t < best->t - t)) best = &*std::prev(it);
  return best && std::abs(best->t - t) <= kMaxDt ? best : nullptr;
}

// camera.txt as intrinsics for a w x h image (read before any frame, so a broken file is
// reported whether or not frames pair up).
Intrinsics read_camera_txt(const fs::path& p, int w, int h) {
  std::vector<double> v;
  for (const TextRow& r : importer::read_text_rows(p, 1 << 16))
    for (const auto& t : r.tokens) v.push_back(importer::parse_number(t, p, r.line, "intrinsics"));
  if (v.size() != 4 && v.size() != 9)
    failf(p, "expected 'fx fy cx cy' or 'fx fy cx cy k1 k2 p1 p2 k3' (4 or 9 numbers), found {}", v.size());
  if (!(v[0] > 0) || !(v[1] > 0)) failf(p, "focal lengths must be > 0 (fx {}, fy {})", v[0], v[1]);
  Intrinsics k = importer::from_opencv_intrinsics(v[0], v[1], v[2], v[3], w, h);
  if (const std::string why = implausible_intrinsics(k); !why.empty()) fail(p, why);
  if (v.size() == 9) {
    const char* names[5] = {"k1", "k2", "p1", "p2", "k3"};
    for (size_t i = 4; i < 9; ++i)
      if (!(std::abs(v[i]) <= importer::kMaxDistortion))
        failf(p, "{} {} is implausible for a lens distortion coefficient (|{}| must be at most {})", names[i - 4], v[i],
              names[i - 4], importer::kMaxDistortion);
    k.distortion.k1 = v[4];
    k.distortion.k2 = v[5];
    k.distortion.p1 = v[6];
    k.distortion.p2 = v[7];
    k.distortion.k3 = v[8];
  }
  return k;
}

// TUM's published colour intrinsics (OpenCV convention) by camera.
Intrinsics default_intrinsics(const fs::path& dir, int w, int h) {
  const std::string name = fs::absolute(dir).lexically_normal().string();
  const bool fr2 = name.find("freiburg2") != std::string::npos, fr3 = name.find("freiburg3") != std::string::npos;
  const char* which = fr2 ? "freiburg2" : fr3 ? "freiburg3" : "freiburg1";
  spdlog::warn("{}: no camera.txt; assuming TUM's published {} intrinsics ({})", dir.string(), which,
               importer::default_size_note(w, h));
  if (fr2) return importer::default_intrinsics_640x480(520.9, 521.0, 325.1, 249.7, w, h);
  if (fr3) return importer::default_intrinsics_640x480(535.4, 539.2, 320.1, 247.6, w, h);
  return importer::default_intrinsics_640x480(517.3, 516.5, 318.6, 255.3, w, h);
}

// One warning for the colour images that are not scans, with the first few names.
void warn_skipped(const fs::path& dir, const std::vector<Stamped>& rgb, std::vector<size_t> skipped, size_t no_depth,
                  size_t no_pose) {
  std::sort(skipped.begin(), skipped.end());
  std::string why, names;
  if (no_depth > 0) why = fmt::format("{} without a depth image", no_depth);
  if (no_pose > 0) why += fmt::format("{}{} without a ground-truth pose", why.empty() ? "" : ", ", no_pose);
  constexpr size_t kNamed = 3;
  for (size_t n = 0; n < std::min(skipped.size(), kNamed); ++n)
    names += (n ? ", " : "") + rgb[skipped[n]].file.filename().string();
  if (skipped.size() > kNamed) names += ", ...";
  spdlog::warn("{}: {} skipped ({} within {} s): {}", dir.string(), counted(skipped.size(), "colour image"), why, kMaxDt,
               names);
}

}  // namespace

bool detect_tum(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "rgb.txt", ec) && fs::is_regular_file(dir / "depth.txt", ec);
}

TexelModel load_tum(const fs::path& dir, const LoadOptions&) {
  const auto rgb = read_list(dir, "rgb.txt");
  const auto depth = read_list(dir, "depth.txt");
  const fs::path gt_path = dir / "groundtruth.txt";
  const auto gt = read_groundtruth(gt_path);
  if (gt.empty()) failf(gt_path, "no poses (every scan needs one within {} s of its colour image)", kMaxDt);
  const auto pairs = associate(rgb, depth, dir / "depth.txt");
  std::error_code ec;
  const bool have_camera = importer::present(dir / "camera.txt");  // a broken link or a folder: its error
  if (have_camera) (void)read_camera_txt(dir / "camera.txt", 0, 0);  // check it now

  TexelModel model;
  bool shape_warned = false;  // a depth image of another shape than its colour image, said once
  model.root = dir;
  // Colour images left out (no depth, or no pose, within kMaxDt): said once, not dropped unseen.
  std::vector<bool> paired(rgb.size());
  for (const auto& [i, j] : pairs) paired[i] = true;
  std::vector<size_t> skipped;
  for (size_t i = 0; i < rgb.size(); ++i)
    if (!paired[i]) skipped.push_back(i);
  const size_t no_depth = skipped.size();
  size_t no_pose = 0;
  std::optional<Intrinsics> k;
  std::map<std::string, int> used;  // image files of the scans so far -> their list's line
  Progress progress("load", pairs.size());
  for (const auto& [i, j] : pairs) {
    progress.step();
    const Pose* pose = nearest_pose(gt, rgb[i].t);
    if (!pose) {
      ++no_pose;
      skipped.push_back(i);
      continue;
    }
    // One image listed at two timestamps would be two scans of one frame, at two poses.
    for (const auto& [list, item] : {std::pair{"rgb.txt", &rgb[i]}, std::pair{"depth.txt", &depth[j]}})
      if (const auto [it, fresh] = used.emplace(item->file.lexically_normal().string(), item->line); !fresh)
        failf(dir / fmt::format("{}:{}", list, item->line), "lists {} again (first at line {}), a second scan of one image",
              fs::relative(item->file, dir).string(), it->second);
    TexelImage s;
    s.name = rgb[i].file.stem().string();
    s.color_path = rgb[i].file;
    s.depth_path = depth[j].file;
    if (!fs::is_regular_file(s.color_path, ec))
      fail(s.color_path, fmt::format("missing colour image (listed in rgb.txt line {})", rgb[i].line));
    if (!fs::is_regular_file(s.depth_path, ec))
      fail(s.depth_path, fmt::format("missing depth image (listed in depth.txt line {})", depth[j].line));
    s.color = load_color(s.color_path);
    if (!k || k->w != s.color.w || k->h != s.color.h)
      k = have_camera ? read_camera_txt(dir / "camera.txt", s.color.w, s.color.h) : default_intrinsics(dir, s.color.w, s.color.h);
    s.color_intrinsics = *k;
    s.world_from_color =
        importer::opengl_pose_from_opencv(pose->m, gt_path, fmt::format("line {}", pose->line));
    const DepthImage d = load_depth(s.depth_path, kTumDepthScale);
    if (!d.integer) fail(s.depth_path, "TUM depth must be a 16-bit PNG (5000 units per metre)");
    // TUM depth is registered to the colour image's pixel grid.
    fill_pinhole_scan(s, d.values, DepthType::Z, coaxial_depth_intrinsics(s, d.values.w, d.values.h, &shape_warned));
    model.scans.push_back(std::move(s));
  }
  spdlog::info("tum: {} colour, {} depth images, {} associated pairs, {} without a ground-truth pose within {} s",
               rgb.size(), depth.size(), pairs.size(), no_pose, kMaxDt);
  if (model.scans.empty())
    failf(dir, "no frames: {} colour/depth pairs within {} s, {} of them without a ground-truth pose in {}", pairs.size(),
          kMaxDt, no_pose, gt_path.filename().string());
  if (!skipped.empty()) warn_skipped(dir, rgb, skipped, no_depth, no_pose);
  return model;
}

}  // namespace texel
