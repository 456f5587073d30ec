// Redwood / Open3D RGB-D layout: color/ + depth/ folders (paired by rgbd.match or by sorted
// name), a trajectory .log (camera-to-world, 5 lines per frame) and an Open3D
// PinholeCameraIntrinsic JSON. Conventions: tests/data/open3d-icl-livingroom-5/SOURCE.md.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>

#include <nlohmann/json.hpp>

#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/core/lower_case.h"
#include "texel/io/atomic_file.h"
#include "texel/io/image_io.h"
#include "texel/io/import_common.h"
#include "texel/io/importers.h"
#include "texel/io/json_parse.h"

namespace fs = std::filesystem;

namespace texel {

namespace {

using importer::TextRow;

struct Pair {
  fs::path color, depth;
  int match_line = 0;  // of rgbd.match, when it paired them
};

// Open3D's PrimeSenseDefault, which Open3D's own examples assume for Redwood data.
constexpr double kPrimeSenseF = 525.0, kPrimeSenseCx = 319.5, kPrimeSenseCy = 239.5;

std::vector<fs::path> log_files(const fs::path& dir) { return importer::list_files(dir, {".log"}); }

fs::path choose_trajectory(const fs::path& dir, const LoadOptions& opts) {
  std::error_code ec;
  if (opts.trajectory) {
    const fs::path& t = *opts.trajectory;
    if (fs::is_regular_file(t, ec)) return t;
    if (t.is_relative() && fs::is_regular_file(dir / t, ec)) return dir / t;
    fail(t, "trajectory file not found (given with --trajectory)");
  }
  if (fs::is_regular_file(dir / "trajectory.log", ec)) return dir / "trajectory.log";
  // Present but not a file (a folder, a dangling link, a link loop): not silently another log.
  if (fs::exists(fs::symlink_status(dir / "trajectory.log", ec)))
    fail(dir / "trajectory.log", "is not a readable file (a folder, or a broken symbolic link?)");
  const auto logs = log_files(dir);
  if (logs.empty()) fail(dir, "no trajectory .log file");
  if (logs.size() > 1) {
    std::string names;
    for (const auto& l : logs) names += (names.empty() ? "" : ", ") + l.filename().string();
    fail(dir, "several trajectory files (" + names + ") and no trajectory.log: choose one with --trajectory");
  }
  if (logs.front().filename() != "trajectory.log")
    spdlog::info("{}: no trajectory.log; the poses come from {}, the only .log file", dir.string(),
                 logs.front().filename().string());
  return logs.front();
}

struct LogEntry {
  Mat4d pose;
  double id = 0;  // the metadata line's first number: the 0-based frame the pose belongs to
  int line = 0;   // of the metadata line
};

// Redwood .log: per frame a metadata line "i i i+1" (Open3D; Redwood's own files end with the
// frame count), then a 4x4 row-major camera-to-world matrix.
std::vector<LogEntry> read_log(const fs::path& p) {
  const auto rows = importer::read_text_rows(p);
  if (rows.size() % 5 != 0)
    failf(p, "expected 5 lines per frame (a metadata line and 4 matrix rows), found {} lines", rows.size());
  std::vector<LogEntry> poses;
  for (size_t f = 0; f < rows.size() / 5; ++f) {
    const TextRow& meta = rows[5 * f];
    if (meta.tokens.size() != 3)
      failf(p.string() + ":" + std::to_string(meta.line), "frame {}: metadata line must hold 3 integers, found {} fields", f,
            meta.tokens.size());
    const auto ids = importer::row_numbers(meta, 0, 3, p, "metadata line");
    for (const double v : ids)
      if (v != std::floor(v))
        failf(p.string() + ":" + std::to_string(meta.line), "frame {}: metadata line must hold 3 integers, found {}", f, v);
    Mat4d m;
    for (int r = 0; r < 4; ++r) {
      const TextRow& row = rows[5 * f + 1 + static_cast<size_t>(r)];
      if (row.tokens.size() != 4)
        failf(p.string() + ":" + std::to_string(row.line), "frame {}: matrix row must hold 4 numbers, found {}", f,
              row.tokens.size());
      const auto v = importer::row_numbers(row, 0, 4, p, "matrix row");
      for (int c = 0; c < 4; ++c) m(r, c) = v[static_cast<size_t>(c)];
    }
    poses.push_back({m, ids[0], meta.line});
  }
  if (poses.empty()) fail(p, "trajectory holds no poses");
  return poses;
}

// Each frame's pose by the metadata's frame id: every id names one of the `frames` frames
// (0-based), and no two name the same one.
std::vector<Mat4d> poses_by_frame_id(const std::vector<LogEntry>& log, size_t frames, const fs::path& p) {
  std::vector<Mat4d> poses(frames);
  std::vector<int> seen(frames, 0);  // line of the entry that claimed the frame
  for (size_t f = 0; f < log.size(); ++f) {
    const LogEntry& e = log[f];
    const std::string at = p.string() + ":" + std::to_string(e.line);
    if (!(e.id >= 0 && e.id < static_cast<double>(frames)))
      failf(at, "frame {}: metadata frame id {} is out of range: the dataset has {} frames (ids 0..{})", f, e.id, frames,
            frames - 1);
    const size_t k = static_cast<size_t>(e.id);
    if (seen[k]) failf(at, "frame {}: metadata frame id {} repeats (line {} has it too)", f, k, seen[k]);
    seen[k] = e.line;
    poses[k] = e.pose;
  }
  return poses;
}

Intrinsics read_intrinsics_json(const fs::path& p, int img_w, int img_h);

// A JSON file whose name says it holds the camera (Open3D names them camera_primesense.json,
// camera_intrinsic.json, intrinsic.json).
bool named_like_intrinsics(const fs::path& p) {
  const std::string n = lower_case(p.filename().string());
  return n.find("camera") != std::string::npos || n.find("intrinsic") != std::string::npos;
}

// An Open3D PinholeCameraIntrinsic: a JSON object with 'intrinsic_matrix' at its top level (parsed,
// not searched for: a PinholeCameraTrajectory or PinholeCameraParameters file holds the key nested,
// under parameters[].intrinsic, and is not one). Returns the object, or null.
nlohmann::json pinhole_intrinsic(const std::string& text, const fs::path& p) {
  try {
    nlohmann::json j = parse_json_text(text, p);
    if (j.is_object() && j.contains("intrinsic_matrix")) return j;
  } catch (const Error&) {
  }
  return nullptr;
}

// The folder's PinholeCameraIntrinsic JSON. Several that agree (matrix and size): the first by name;
// several that differ: refused, naming them, as several trajectories are. Without one, a JSON
// named like an intrinsics file or mentioning 'intrinsic_matrix' is a broken one (empty, not an
// object, the key only nested): refused, naming it, rather than replaced by the default camera.
std::optional<fs::path> find_intrinsics_json(const fs::path& dir) {
  std::vector<std::pair<fs::path, nlohmann::json>> found;
  std::optional<fs::path> broken;
  for (const auto& p : importer::list_entries(dir, {".json"})) {
    // One named like an intrinsics file that cannot be read (a broken link, a folder, a FIFO)
    // says so: skipped, the default camera would stand in for it.
    if (std::error_code ec; !fs::is_regular_file(p, ec)) {
      if (named_like_intrinsics(p)) (void)read_file(p, 1 << 20);  // throws, naming what it is
      continue;
    }
    const std::string text = read_file(p, 1 << 20);
    if (nlohmann::json j = pinhole_intrinsic(text, p); !j.is_null()) {
      found.emplace_back(p, std::move(j));
    } else if (!broken && (named_like_intrinsics(p) || text.find("\"intrinsic_matrix\"") != std::string::npos)) {
      broken = p;
    }
  }
  if (found.size() > 1) {
    const auto camera = [](const nlohmann::json& j) {
      return nlohmann::json{j.at("intrinsic_matrix"), j.value("width", nlohmann::json()), j.value("height", nlohmann::json())};
    };
    std::string names;
    bool differ = false;
    for (const auto& [p, j] : found) {
      names += (names.empty() ? "" : ", ") + p.filename().string();
      differ = differ || camera(j) != camera(found.front().second);
    }
    if (differ) fail(dir, "several PinholeCameraIntrinsic JSONs that differ (" + names + "): keep only the right one");
    spdlog::info("{}: several PinholeCameraIntrinsic JSONs, all the same camera ({}); using {}", dir.string(), names,
                 found.front().first.filename().string());
  }
  if (!found.empty()) return found.front().first;
  if (broken) {
    (void)read_intrinsics_json(*broken, 0, 0);  // throws, saying what is wrong with the file
    fail(*broken, "not an Open3D PinholeCameraIntrinsic JSON (no 'intrinsic_matrix')");
  }
  return std::nullopt;
}

Intrinsics read_intrinsics_json(const fs::path& p, int img_w, int img_h) {
  const nlohmann::json j = parse_json_text(read_file(p, 1 << 20), p);
  if (!j.is_object()) failf(p, "expected a JSON object with 'intrinsic_matrix' (Open3D PinholeCameraIntrinsic), got {}", j.type_name());
  if (!j.contains("intrinsic_matrix")) fail(p, "expected a JSON object with 'intrinsic_matrix' (Open3D PinholeCameraIntrinsic), found none");
  const auto& m = j.at("intrinsic_matrix");
  if (!m.is_array() || m.size() != 9) fail(p, "'intrinsic_matrix' must be an array of 9 numbers (column-major 3x3)");
  double k[9];
  for (size_t i = 0; i < 9; ++i) {
    if (!m[i].is_number()) fail(p, "'intrinsic_matrix' holds a non-number");
    k[i] = m[i].get<double>();
    if (!std::isfinite(k[i])) fail(p, "'intrinsic_matrix' holds a non-finite value");
  }
  // Column-major: [fx, 0, 0,  s, fy, 0,  cx, cy, 1].
  if (!(k[0] > 0) || !(k[4] > 0)) failf(p, "focal lengths must be > 0 (fx {}, fy {})", k[0], k[4]);
  // Rounding (1e-17) off a 0 is no skew; a real one would be dropped, and the image sheared.
  const double tiny = 1e-6 * k[0];
  if (k[2] != 0 || k[5] != 0 || k[8] != 1 || std::abs(k[1]) > tiny)
    fail(p, "'intrinsic_matrix' is not a column-major camera matrix (expected [fx, 0, 0, s, fy, 0, cx, cy, 1])");
  if (std::abs(k[3]) > tiny)
    failf(p, "'intrinsic_matrix' has a skew of {} (its 4th number); texel's cameras have none", k[3]);
  int size[2] = {img_w, img_h};
  for (int i = 0; i < 2; ++i) {
    const char* key = i == 0 ? "width" : "height";
    if (!j.contains(key)) continue;
    if (!j[key].is_number_integer() || j[key].get<double>() < 1 || j[key].get<double>() > 1e6)
      failf(p, "'{}' must be a positive integer (at most 1000000), not {}", key, j[key].dump());
    size[i] = j[key].get<int>();
  }
  const int w = size[0], h = size[1];
  if (w != img_w || h != img_h) failf(p, "intrinsics are for {}x{} but the colour images are {}x{}", w, h, img_w, img_h);
  const Intrinsics in = importer::from_opencv_intrinsics(k[0], k[4], k[6], k[7], w, h);
  if (const std::string why = implausible_intrinsics(in); !why.empty()) fail(p, why);
  return in;
}

std::vector<Pair> read_match(const fs::path& dir) {
  const fs::path p = dir / "rgbd.match";
  std::vector<Pair> pairs;
  std::map<std::string, int> seen;  // image -> the line that lists it
  for (const TextRow& r : importer::read_text_rows(p)) {
    if (r.tokens.size() != 2)
      failf(p.string() + ":" + std::to_string(r.line), "expected 'depth/FILE color/FILE', found {} fields", r.tokens.size());
    // An image listed twice would be one frame twice, the second at another frame's pose.
    for (const std::string& name : {r.tokens[0], r.tokens[1]})
      if (const auto [it, fresh] = seen.emplace(fs::path(name).lexically_normal().string(), r.line); !fresh)
        failf(p.string() + ":" + std::to_string(r.line), "lists {} again (first at line {})", name, it->second);
    pairs.push_back({dir / r.tokens[1], dir / r.tokens[0], r.line});
  }
  return pairs;
}

std::vector<Pair> sorted_pairs(const fs::path& dir) {
  const auto colors = importer::list_files(dir / "color", {".jpg", ".jpeg", ".png"});
  const auto depths = importer::list_files(dir / "depth", {".png", ".exr", ".pfm", ".tif", ".tiff"});
  if (colors.size() != depths.size())
    failf(dir, "color/ holds {} images but depth/ holds {} (add an rgbd.match to pair them)", colors.size(), depths.size());
  std::vector<Pair> pairs;
  for (size_t i = 0; i < colors.size(); ++i) pairs.push_back({colors[i], depths[i]});
  return pairs;
}

}  // namespace

bool detect_redwood(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir / "color", ec) && fs::is_directory(dir / "depth", ec) && !log_files(dir).empty();
}

TexelModel load_redwood(const fs::path& dir, const LoadOptions& opts) {
  std::error_code ec;
  const std::vector<Pair> pairs = importer::present(dir / "rgbd.match") ? read_match(dir) : sorted_pairs(dir);
  if (pairs.empty()) fail(dir, "no frames (color/ is empty)");
  const fs::path traj = choose_trajectory(dir, opts);
  const std::vector<LogEntry> log = read_log(traj);
  if (log.size() != pairs.size())
    failf(traj, "holds {} poses but the dataset has {} frames", log.size(), pairs.size());
  const std::vector<Mat4d> poses = poses_by_frame_id(log, pairs.size(), traj);
  const std::optional<fs::path> kfile = find_intrinsics_json(dir);
  spdlog::info("redwood: {} frames, trajectory {}", pairs.size(), traj.filename().string());

  TexelModel model;
  bool shape_warned = false;  // a depth image of another shape than its colour image, said once
  model.root = dir;
  Progress progress("load", pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    TexelImage s;
    s.name = pairs[i].color.stem().string();
    s.color_path = pairs[i].color;
    s.depth_path = pairs[i].depth;
    const std::string listed =
        pairs[i].match_line ? fmt::format(" (listed in rgbd.match line {})", pairs[i].match_line) : std::string();
    if (!fs::is_regular_file(s.color_path, ec)) fail(s.color_path, "missing colour image" + listed);
    if (!fs::is_regular_file(s.depth_path, ec)) fail(s.depth_path, "missing depth image" + listed);
    s.color = load_color(s.color_path);
    if (!kfile && i == 0)
      spdlog::warn("{}: no PinholeCameraIntrinsic JSON; assuming Open3D's PrimeSense default (f 525, {})", dir.string(),
                   importer::default_size_note(s.color.w, s.color.h));
    s.color_intrinsics = kfile ? read_intrinsics_json(*kfile, s.color.w, s.color.h)
                               : importer::default_intrinsics_640x480(kPrimeSenseF, kPrimeSenseF, kPrimeSenseCx,
                                                                      kPrimeSenseCy, s.color.w, s.color.h);
    s.world_from_color = importer::opengl_pose_from_opencv(poses[i], traj, fmt::format("frame {}", i));
    const DepthImage d = load_depth(s.depth_path, std::nullopt);  // 16-bit PNG: millimetres
    // Redwood depth is registered to the colour image (co-axial); scale if the sizes differ.
    fill_pinhole_scan(s, d.values, DepthType::Z, coaxial_depth_intrinsics(s, d.values.w, d.values.h, &shape_warned));
    model.scans.push_back(std::move(s));
    progress.step();
  }
  return model;
}

}  // namespace texel
