#include "io/importer_fixtures.h"

#include <fstream>

#include <fmt/format.h>

#include "texel/io/image_io.h"
#include "texel/io/importers.h"

namespace fs = std::filesystem;

namespace texel::test {

void copy_sample(const fs::path& from, const fs::path& to) {
  fs::create_directories(to.parent_path());
  fs::copy(from, to, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
}

fs::path sevenscenes_subset(const fs::path& to, const std::vector<std::string>& ids) {
  fs::create_directories(to);
  const fs::path src = sevenscenes_dir();
  fs::copy_file(src / "camera-intrinsics.txt", to / "camera-intrinsics.txt");
  for (const auto& id : ids)
    for (const char* ext : {".color.jpg", ".depth.png", ".pose.txt"}) fs::copy_file(src / (id + ext), to / (id + ext));
  return to;
}

TumFixture make_tum_fixture(const fs::path& to, const std::vector<std::string>& ids, bool with_camera) {
  const fs::path seven = sevenscenes_subset(to.parent_path() / (to.filename().string() + "-7scenes"), ids);
  const TexelModel m = load_7scenes(seven, {});
  fs::create_directories(to / "rgb");
  fs::create_directories(to / "depth");
  std::ofstream rgb(to / "rgb.txt"), depth(to / "depth.txt"), gt(to / "groundtruth.txt");
  rgb << "# color images\n# timestamp filename\n";
  depth << "# depth maps\n# timestamp filename\n";
  gt << "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
  const double t0 = 1305031102.0;
  auto gt_line = [&](double t, const Mat4d& cv) {
    const Eigen::Quaterniond q(Mat3d(cv.block<3, 3>(0, 0)));
    gt << fmt::format("{:.6f} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", t, cv(0, 3), cv(1, 3), cv(2, 3),
                      q.x(), q.y(), q.z(), q.w());
  };
  for (size_t k = 0; k < ids.size(); ++k) {
    const double t = t0 + 0.5 * static_cast<double>(k);
    const std::string rname = fmt::format("{:.6f}", t), dname = fmt::format("{:.6f}", t + 0.008);
    fs::copy_file(seven / (ids[k] + ".color.jpg"), to / "rgb" / (rname + ".jpg"));
    const DepthImage mm = load_depth(seven / (ids[k] + ".depth.png"), 1.0);  // raw millimetres
    ImageU16 d(mm.values.w, mm.values.h, 1);
    for (size_t i = 0; i < d.data.size(); ++i) d.data[i] = static_cast<uint16_t>(mm.values.data[i] * 5 + 0.5f);
    save_png16(to / "depth" / (dname + ".png"), d);
    rgb << rname << " rgb/" << rname << ".jpg\n";
    depth << dname << " depth/" << dname << ".png\n";
    const Mat4d cv = m.scans[k].world_from_color * opencv_to_opengl();  // back to OpenCV axes
    gt_line(t - 0.05, Mat4d::Identity());  // decoys: farther from the colour stamp than the true pose
    gt_line(t + 0.004, cv);
    gt_line(t + 0.03, Mat4d::Identity());
  }
  // A colour image whose nearest depth is 0.03 s away, and a pair without ground truth.
  const std::string first_rgb = fmt::format("{:.6f}", t0);
  const std::string first_depth = fmt::format("{:.6f}", t0 + 0.008);
  rgb << fmt::format("{:.6f} rgb/{}.jpg\n", t0 + 100, first_rgb);
  depth << fmt::format("{:.6f} depth/{}.png\n", t0 + 100.03, first_depth);
  rgb << fmt::format("{:.6f} rgb/{}.jpg\n", t0 + 200, first_rgb);
  depth << fmt::format("{:.6f} depth/{}.png\n", t0 + 200.001, first_depth);
  if (with_camera) std::ofstream(to / "camera.txt") << "# fx fy cx cy (OpenCV convention)\n585 585 320 240\n";
  return {to, ids};
}

}  // namespace texel::test
