// Microsoft 7-Scenes layout: frame-NNNNNN.color.{png,jpg}, frame-NNNNNN.depth.png (16-bit mm,
// 0 and 65535 = no return), frame-NNNNNN.pose.txt (4x4 camera-to-world, OpenCV axes) and, as
// tsdf-fusion ships it, camera-intrinsics.txt (3x3 K). Conventions:
// tests/data/7scenes-redkitchen-20/SOURCE.md.
#include <cmath>
#include <map>

#include "texel/core/plural.h"
#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/core/lower_case.h"
#include "texel/io/image_io.h"
#include "texel/io/import_common.h"
#include "texel/io/importers.h"

namespace fs = std::filesystem;

namespace texel {

namespace {

// The 7-Scenes documentation's Kinect values, for sequences without camera-intrinsics.txt.
constexpr double kDefaultF = 585.0, kDefaultCx = 320.0, kDefaultCy = 240.0;
constexpr std::string_view kPoseSuffix = ".pose.txt";

// Frame ids ("frame-000200") of every pose file, sorted.
std::vector<std::string> frame_ids(const fs::path& dir) {
  std::vector<std::string> ids;
  // Every entry so named, a folder or a broken link too: reading it says what is wrong with it
  // (skipped, its frame would be dropped as one without a pose).
  for (const fs::path& p : importer::list_entries(dir, {".txt"})) {
    const std::string n = p.filename().string();
    if (n.rfind("frame-", 0) == 0 && n.size() > kPoseSuffix.size() && n.ends_with(kPoseSuffix))
      ids.push_back(n.substr(0, n.size() - kPoseSuffix.size()));
  }
  return ids;
}

struct K3 {
  double fx, fy, cx, cy;
};

K3 read_intrinsics(const fs::path& p) {
  const auto rows = importer::read_text_rows(p, 1 << 16);
  std::vector<double> v;
  for (const auto& r : rows)
    for (const auto& t : r.tokens) v.push_back(importer::parse_number(t, p, r.line, "3x3 camera matrix"));
  if (v.size() != 9) failf(p, "expected a 3x3 camera matrix (9 numbers), found {}", v.size());
  if (v[3] != 0 || v[6] != 0 || v[7] != 0 || v[8] != 1)
    fail(p, "not a camera matrix (expected rows 'fx 0 cx', '0 fy cy', '0 0 1')");
  if (!(v[0] > 0) || !(v[4] > 0)) failf(p, "focal lengths must be > 0 (fx {}, fy {})", v[0], v[4]);
  // Rounding (1e-17) is no skew; a real one would be dropped, and the image sheared.
  if (std::abs(v[1]) > 1e-6 * v[0])
    failf(p, "the camera matrix has a skew of {} (row 1, column 2); texel's cameras have none", v[1]);
  return {v[0], v[4], v[2], v[5]};
}

}  // namespace

bool detect_7scenes(const fs::path& dir) { return !frame_ids(dir).empty(); }

TexelModel load_7scenes(const fs::path& dir, const LoadOptions&) {
  const auto ids = frame_ids(dir);
  if (ids.empty()) fail(dir, "no frame-NNNNNN.pose.txt files");
  std::error_code ec;
  const fs::path kfile = dir / "camera-intrinsics.txt";
  K3 k{kDefaultF, kDefaultF, kDefaultCx, kDefaultCy};
  const bool have_kfile = importer::present(kfile);  // a broken link or a folder: its error
  if (have_kfile) k = read_intrinsics(kfile);
  spdlog::info("7scenes: {} frames", ids.size());
  // Each frame's colour image, its extension in any case (.png before .jpg). A colour image
  // without a pose file cannot be placed: say so rather than drop it unseen.
  std::map<std::string, fs::path> colors;
  size_t unposed = 0;
  std::string first;
  for (const fs::path& p : importer::list_files(dir, {".png", ".jpg"})) {
    const std::string n = p.filename().string();
    const size_t dot = n.rfind(".color.");
    if (n.rfind("frame-", 0) != 0 || dot == std::string::npos) continue;
    const std::string id = n.substr(0, dot);
    if (!std::binary_search(ids.begin(), ids.end(), id)) {
      if (unposed++ == 0) first = n;
    } else if (const auto [it, fresh] = colors.emplace(id, p); !fresh && lower_extension(p) == ".png") {
      it->second = p;
    }
  }
  if (unposed > 0)
    spdlog::warn("{}: {} without a .pose.txt {} skipped ({}{})", dir.string(), counted(unposed, "colour frame"),
                 unposed == 1 ? "is" : "are", unposed == 1 ? "" : "the first: ", first);

  // The file's camera matrix is for the images as stored; the Kinect defaults are for 640x480.
  const auto intrinsics = [&](int w, int h) {
    return have_kfile ? importer::from_opencv_intrinsics(k.fx, k.fy, k.cx, k.cy, w, h)
                      : importer::default_intrinsics_640x480(k.fx, k.fy, k.cx, k.cy, w, h);
  };
  TexelModel model;
  bool shape_warned = false;  // a depth image of another shape than its colour image, said once
  model.root = dir;
  Progress progress("load", ids.size());
  for (const std::string& id : ids) {
    TexelImage s;
    s.name = id;
    const auto color = colors.find(id);
    if (color == colors.end()) fail(dir / (id + ".color.png"), "missing colour image (nor .color.jpg)");
    s.color_path = color->second;
    s.depth_path = dir / (id + ".depth.png");
    if (!fs::exists(s.depth_path, ec)) fail(s.depth_path, "missing depth image");
    const fs::path pose_path = dir / (id + ".pose.txt");
    s.world_from_color = importer::opengl_pose_from_opencv(importer::read_matrix4_file(pose_path), pose_path, "camera-to-world");
    // A frame of another size is refused from its header, before a decode that could take gigabytes.
    if (!model.scans.empty()) {
      const TexelImage& first_scan = model.scans.front();
      if (const ImageHeader hd = probe_image_file(s.color_path); hd.w != first_scan.color.w || hd.h != first_scan.color.h)
        failf(s.color_path, "colour image is {}x{} but {} is {}x{} (one camera matrix serves every frame)", hd.w, hd.h,
              first_scan.color_path.filename().string(), first_scan.color.w, first_scan.color.h);
    }
    s.color = load_color(s.color_path);
    // One camera matrix serves every frame: it is for the first frame's image size, and a frame
    // of another size would be read with a matrix that does not fit it.
    if (model.scans.empty()) {
      if (!have_kfile)
        spdlog::warn("{}: no camera-intrinsics.txt; assuming the 7-Scenes Kinect values (f 585, c 320 240, {})",
                     dir.string(), importer::default_size_note(s.color.w, s.color.h));
      if (const std::string why = implausible_intrinsics(intrinsics(s.color.w, s.color.h)); !why.empty())
        fail(have_kfile ? kfile : s.color_path,
             fmt::format("{}{} (for {}, {}x{})", have_kfile ? "" : "the 7-Scenes default intrinsics: ", why,
                         s.color_path.filename().string(), s.color.w, s.color.h));
    }
    s.color_intrinsics = intrinsics(s.color.w, s.color.h);
    const DepthImage d = load_depth(s.depth_path, 0.001);  // millimetres; 0 and 65535 = no return
    if (!d.integer) fail(s.depth_path, "7-Scenes depth must be a 16-bit PNG in millimetres");
    // The same K serves colour and depth (tsdf-fusion's convention; raw Kinect frames are not
    // registered, so colour may sit a few pixels off the depth).
    fill_pinhole_scan(s, d.values, DepthType::Z, coaxial_depth_intrinsics(s, d.values.w, d.values.h, &shape_warned));
    model.scans.push_back(std::move(s));
    progress.step();
  }
  return model;
}

}  // namespace texel
