// Golden images of every mode on a small synthetic scene, compared with explicit PSNR and
// max-error thresholds. On failure the actual image and a difference image are written next to
// the build (golden-failures/); TEXEL_UPDATE_GOLDEN=1 rewrites the references (README.md).
#include <array>
#include <cstdlib>
#include <filesystem>
#include <set>

#include "render/render_support.h"
#include "texel/io/image_io.h"

using namespace texel;
using namespace texel::test;
using render::Mode;

namespace fs = std::filesystem;

namespace {

TexelModel golden_scene() {
  Scene s;
  const Eigen::Vector3i a(230, 200, 60), b(30, 90, 160), c(200, 60, 60);
  s.rects.push_back(Rect{2, 0.5, {-1.5, -1.0}, {0.0, 1.0}, a, b, 0.15});
  s.rects.push_back(Rect{2, 0.0, {0.0, -1.0}, {1.5, 1.0}, b, a, 0.1});
  s.rects.push_back(Rect{0, 0.0, {-1.0, 0.0}, {1.0, 0.5}, a, c, 0.12});
  std::vector<TexelImage> scans;
  const Vec3d eyes[3] = {{0.3, 0, 3}, {2.5, 0.4, 1.2}, {-1, -1.5, 2.5}};
  for (int i = 0; i < 3; ++i)
    scans.push_back(scan_scene(s, look_at(eyes[i], {0, 0, 0.2}, Vec3d(0, 0, 1)), {80, 60, 70, 0.003, uint32_t(i + 1)}));
  return make_model(std::move(scans));
}

void check_golden(const std::string& name, const ImageU8& actual, double min_psnr, int max_error) {
  const fs::path ref = fs::path(TEXEL_GOLDEN_DIR) / (name + ".png");
  if (std::getenv("TEXEL_UPDATE_GOLDEN")) {
    save_png(ref, actual);
    std::printf("updated %s\n", ref.c_str());
    return;
  }
  ASSERT_TRUE(fs::exists(ref)) << ref << " missing; run with TEXEL_UPDATE_GOLDEN=1";
  const ImageU8 expected = load_color(ref, true);
  ASSERT_EQ(expected.w, actual.w);
  ASSERT_EQ(expected.h, actual.h);
  const double db = psnr_rgb(expected, actual);
  const int err = max_abs_diff(expected, actual);
  std::printf("%s: PSNR %.2f dB, max error %d\n", name.c_str(), db, err);
  if (db >= min_psnr && err <= max_error) return;
  const fs::path out = fs::path(TEXEL_GOLDEN_FAILURES);
  fs::create_directories(out);
  ImageU8 diff(actual.w, actual.h, 4);
  for (size_t i = 0; i < diff.data.size(); ++i)
    diff.data[i] = (i % 4 == 3) ? 255 : static_cast<uint8_t>(std::min(255, 4 * std::abs(int(actual.data[i]) - int(expected.data[i]))));
  save_png(out / (name + ".actual.png"), actual);
  save_png(out / (name + ".diff.png"), diff);
  ADD_FAILURE() << name << ": PSNR " << db << " dB (min " << min_psnr << "), max error " << err << " (max "
                << max_error << "); wrote " << (out / (name + ".actual.png")) << " and the difference image";
}

}  // namespace

TEST(Golden, EveryMode) {
  const TexelModel m = golden_scene();
  render::Renderer r(gl(), m);
  const CameraView v = make_view(look_at({2.2, -1.0, 2.2}, {0, 0, 0.2}, Vec3d(0, 0, 1)), 160, 120, 130);
  for (Mode mode : {Mode::Default, Mode::ScanId, Mode::Reliability, Mode::Best, Mode::Blend}) {
    render::RenderOptions o;
    o.mode = mode;
    o.compositor = render::Compositor::Projective;  // the references are its images (auto may pick passes)
    const auto res = r.render(v, o);
    // Same driver, same image; the thresholds leave room for another rasterizer's rounding.
    check_golden(render::to_string(mode), res.rgba, 40.0, 48);
    if (mode == Mode::ScanId) {  // labels, also where the supersamples of a pixel disagree: never a mean
      const auto rgb = [&](size_t i) {
        return std::array<uint8_t, 3>{res.rgba.data[i], res.rgba.data[i + 1], res.rgba.data[i + 2]};
      };
      std::set<std::array<uint8_t, 3>> labels;  // the colours of fully covered pixels
      for (size_t i = 0; i < res.rgba.data.size(); i += 4)
        if (res.rgba.data[i + 3] == 255) labels.insert(rgb(i));
      EXPECT_LE(labels.size(), m.scans.size()) << "scan-id shows colours that are no scan's label";
      size_t odd = 0;
      for (size_t i = 0; i < res.rgba.data.size(); i += 4) odd += res.rgba.data[i + 3] > 0 && !labels.count(rgb(i));
      EXPECT_EQ(odd, 0u) << "pixels at an edge show a colour no fully covered pixel shows";
    }
  }
}
