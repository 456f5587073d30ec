// Leave-one-out on the real 7-Scenes capture: scan k's colour camera rendered from its
// neighbours; best and blend must be closer to scan k's photo than default is.
#include "render/render_support.h"
#include "texel/core/error.h"
#include "texel/eval/metrics.h"
#include "texel/io/dataset.h"

using namespace texel;
using namespace texel::test;
using render::Mode;

TEST(RealCapture, SevenScenesLeaveOneOutBestAndBlendBeatDefault) {
  TexelModel full;
  try {
    full = load_dataset(data_dir() / "7scenes-redkitchen-20");
  } catch (const Error& e) {
    GTEST_SKIP() << "7-Scenes importer not in this build: " << e.what();
  }
  // Scan 10 and its six nearest frames (every copied frame is ~7 cm from the next).
  TexelModel m = full;
  m.scans.assign(full.scans.begin() + 7, full.scans.begin() + 14);
  m.finalize();
  const int k = 3;
  const TexelImage& held = m.scans[k];
  ImageU8 mask(held.color.w, held.color.h, 1, 0);
  for (int y = 0; y < mask.h; ++y)
    for (int x = 0; x < mask.w; ++x) {
      const int u = x * held.grid.w / mask.w, v = y * held.grid.h / mask.h;
      mask.at(x, y) = held.valid(u, v) ? 255 : 0;
    }
  render::Renderer r(gl(), m);
  const CameraView view = m.scan_view(k);
  double db[3] = {0, 0, 0};
  const Mode modes[3] = {Mode::Default, Mode::Best, Mode::Blend};
  for (int i = 0; i < 3; ++i) {
    render::RenderOptions o;
    o.mode = modes[i];
    o.samples = 1;
    o.exclude_scans = {k};
    const auto res = r.render(view, o);
    db[i] = eval::psnr(res.rgba, held.color, &mask);
    std::printf("7-Scenes %s, scan %s left out: PSNR %.2f dB over its valid depth (coverage %.3f), %.0f ms\n",
                render::to_string(modes[i]), held.name.c_str(), db[i], eval::coverage(res.rgba, &mask), res.gpu_ms);
  }
  EXPECT_GT(db[1], db[0]);
  EXPECT_GT(db[2], db[0]);
}
