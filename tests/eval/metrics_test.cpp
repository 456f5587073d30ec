// Validation of the fidelity metrics (issue 5): identical images, analytic PSNR, SSIM against
// a reference implementation, compositing and coverage.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>

#include "support/test_support.h"
#include "texel/eval/evaluate.h"
#include "texel/eval/metrics.h"
#include "texel/io/image_io.h"

using namespace texel;
using namespace texel::eval;

namespace {

// Integer hash (deterministic on every platform, unlike std:: distributions).
uint32_t hash3(uint32_t x, uint32_t y, uint32_t c) {
  uint32_t h = x * 73856093u ^ y * 19349663u ^ c * 83492791u;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return h;
}

// A textured image with values in [30, 225], so +-30 never clips.
ImageU8 textured(int w, int h) {
  ImageU8 img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const double v = 128 + 60 * std::sin(x * 0.21 + c) * std::cos(y * 0.17) + int(hash3(x, y, c) % 31) - 15;
        img.at(x, y, c) = static_cast<uint8_t>(std::lround(std::clamp(v, 30.0, 225.0)));
      }
  return img;
}

// The fixed SSIM pair: `a` and a degraded copy (a brightness step, a 3x3 box blur on the
// left half, hash noise of +-12 on the right half).
void ssim_pair(ImageU8& a, ImageU8& b) {
  const int w = 96, h = 80;
  a = textured(w, h);
  b = ImageU8(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        double v;
        if (x < w / 2) {
          double s = 0;
          int n = 0;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const int xx = std::clamp(x + dx, 0, w - 1), yy = std::clamp(y + dy, 0, h - 1);
              s += a.at(xx, yy, c);
              ++n;
            }
          v = s / n;
        } else {
          v = a.at(x, y, c) + int(hash3(y, x, c + 7) % 25) - 12;
        }
        if (y > h / 2) v += 10;
        b.at(x, y, c) = static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
      }
}

}  // namespace

TEST(Metrics, IdenticalImagesGiveInfinitePsnrAndSsimOne) {
  const ImageU8 a = textured(64, 48);
  EXPECT_TRUE(std::isinf(psnr(a, a)) && psnr(a, a) > 0);
  EXPECT_DOUBLE_EQ(mse(a, a), 0.0);
  EXPECT_NEAR(ssim(a, a), 1.0, 1e-12);
  ImageU8 mask(64, 48, 1, 0);
  mask.at(10, 10) = 255;
  EXPECT_TRUE(std::isinf(psnr(a, a, &mask)));
  EXPECT_NEAR(ssim(a, a, &mask), 1.0, 1e-12);
}

TEST(Metrics, KnownNoiseGivesAnalyticPsnr) {
  // +-s on every channel with a pseudo-random sign: MSE is exactly s^2 (no clipping), so
  // PSNR = 20 log10(255 / s).
  const ImageU8 a = textured(128, 96);
  for (int s : {1, 3, 10, 30}) {
    ImageU8 b = a;
    std::mt19937 rng(1234 + s);
    for (auto& v : b.data) v = static_cast<uint8_t>(v + ((rng() & 1) ? s : -s));
    const double expected = 20 * std::log10(255.0 / s);
    EXPECT_NEAR(psnr(a, b), expected, 0.01) << "s = " << s;
    EXPECT_NEAR(mse(a, b), double(s) * s, 1e-9);
  }
}

TEST(Metrics, PsnrCountsOnlyTheMask) {
  const ImageU8 a = textured(32, 32);
  ImageU8 b = a;
  ImageU8 mask(32, 32, 1, 0);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 16; ++x) mask.at(x, y) = 1;
  // Damage only outside the mask: infinite inside it.
  for (int y = 0; y < 32; ++y)
    for (int x = 16; x < 32; ++x) b.at(x, y, 0) = 0;
  EXPECT_TRUE(std::isinf(psnr(a, b, &mask)));
  EXPECT_FALSE(std::isinf(psnr(a, b)));
  const ImageU8 empty(32, 32, 1, 0);
  EXPECT_TRUE(std::isnan(psnr(a, b, &empty)));
  EXPECT_TRUE(std::isnan(ssim(a, b, &empty)));
}

TEST(Metrics, SsimMatchesScikitImage) {
  ImageU8 a, b;
  ssim_pair(a, b);
  // Reference value, computed once with scikit-image 0.19.3 (Debian 12 python3-skimage
  // 0.19.3-8) on the pair written by `TEXEL_SSIM_PAIR_DIR=/tmp/p build/bin/eval_test`:
  //   /usr/bin/python3 -c "from skimage.io import imread; from skimage.metrics import
  //     structural_similarity as s; a = imread('/tmp/p/a.png'); b = imread('/tmp/p/b.png');
  //     print(s(a, b, gaussian_weights=True, sigma=1.5, use_sample_covariance=False,
  //     data_range=255, channel_axis=2))"
  //   -> 0.8489225275100472
  // skimage averages its map with a 5-pixel border cropped; the same crop is the mask here.
  if (const char* dir = std::getenv("TEXEL_SSIM_PAIR_DIR")) {
    save_png(std::filesystem::path(dir) / "a.png", a);
    save_png(std::filesystem::path(dir) / "b.png", b);
  }
  ImageU8 interior(a.w, a.h, 1, 0);
  for (int y = 5; y < a.h - 5; ++y)
    for (int x = 5; x < a.w - 5; ++x) interior.at(x, y) = 1;
  const double ref = 0.8489225275100472;
  const double got = ssim(a, b, &interior);
  std::printf("SSIM of the fixed pair: %.6f (scikit-image %.6f), full image %.6f\n", got, ref, ssim(a, b));
  EXPECT_NEAR(got, ref, 1e-3);
  EXPECT_LT(got, 0.99);  // the pair is not trivially similar
}

TEST(Metrics, SsimIsSymmetricAndDropsWithNoise) {
  const ImageU8 a = textured(64, 64);
  ImageU8 b1 = a, b2 = a;
  std::mt19937 rng(7);
  for (size_t i = 0; i < a.data.size(); ++i) {
    const bool up = rng() & 1;
    b1.data[i] = static_cast<uint8_t>(a.data[i] + (up ? 3 : -3));
    b2.data[i] = static_cast<uint8_t>(a.data[i] + (up ? 25 : -25));
  }
  EXPECT_NEAR(ssim(a, b1), ssim(b1, a), 1e-6);
  EXPECT_GT(ssim(a, b1), ssim(a, b2));
  EXPECT_LT(ssim(a, b2), 0.9);
}

TEST(Metrics, CompositeOnBlackRoundsStraightAlpha) {
  ImageU8 rgba(4, 1, 4);
  const uint8_t px[4][4] = {{255, 255, 255, 255}, {200, 100, 50, 128}, {255, 0, 10, 0}, {3, 1, 2, 127}};
  for (int x = 0; x < 4; ++x)
    for (int c = 0; c < 4; ++c) rgba.at(x, 0, c) = px[x][c];
  const ImageU8 rgb = composite_on_black(rgba);
  ASSERT_EQ(rgb.c, 3);
  EXPECT_EQ(rgb.at(0, 0, 0), 255);
  EXPECT_EQ(rgb.at(1, 0, 0), 100);  // 200 * 128 / 255 = 100.39
  EXPECT_EQ(rgb.at(1, 0, 1), 50);   // 50.20
  EXPECT_EQ(rgb.at(1, 0, 2), 25);   // 25.10
  EXPECT_EQ(rgb.at(2, 0, 0), 0);
  EXPECT_EQ(rgb.at(3, 0, 0), 1);    // 3 * 127 / 255 = 1.49
  const ImageU8 m = alpha_mask(rgba);
  EXPECT_EQ(m.at(0, 0), 255);
  EXPECT_EQ(m.at(1, 0), 255);
  EXPECT_EQ(m.at(2, 0), 0);
  EXPECT_EQ(m.at(3, 0), 0);
  // A hole in a render is an error against the ground truth: black vs grey.
  ImageU8 gt(4, 1, 3, 128), hole = rgba;
  EXPECT_NEAR(coverage(hole), 0.5, 1e-12);
  EXPECT_FALSE(std::isinf(psnr(gt, hole)));
}

TEST(Metrics, CoverageIsFractionOfMask) {
  ImageU8 r(10, 10, 4, 0);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 3; ++x) r.at(x, y, 3) = 255;
  ImageU8 mask(10, 10, 1, 0);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 5; ++x) mask.at(x, y) = 255;
  EXPECT_NEAR(coverage(r, &mask), 0.6, 1e-12);
  EXPECT_NEAR(coverage(r), 0.3, 1e-12);
  EXPECT_EQ(mask_count(&mask, 10, 10), 50u);
}

// Nothing to measure (an empty mask, no covered pixel with a true depth) is NaN in memory, null in
// report.json and "n/a" on the console and in report.md: never "nan".
TEST(Metrics, EmptyMeasuresPrintAsNotAvailable) {
  const double nan = std::nan("");
  EXPECT_EQ(format_measure(nan, 2), "n/a");
  EXPECT_EQ(format_measure(nan, 2, "mm"), "n/a");
  EXPECT_EQ(format_measure(std::numeric_limits<double>::infinity(), 2, "dB"), "inf dB");
  EXPECT_EQ(format_measure(12.3456, 2, "mm"), "12.35 mm");
  EXPECT_EQ(format_measure(0.5, 4), "0.5000");

  ModeSummary s;
  s.mode = "default";
  s.psnr = 4.55;
  s.ssim = 0.0002;
  s.coverage = 0;
  s.views = 1;
  s.depth_views = 1;  // a view with a true depth, none of it covered: no error, 0 within 1 %
  s.depth_inliers = 0;
  const std::string line = summary_line(s);
  EXPECT_NE(line.find("default  PSNR   4.55 dB  SSIM 0.0002  coverage 0.0000  (1 view)"), std::string::npos) << line;
  EXPECT_EQ(line.find("nan"), std::string::npos) << line;
  EXPECT_NE(line.find("depth error n/a, 0.0000 within 1 %"), std::string::npos) << line;
  s.depth_mae = 0.0042;
  EXPECT_NE(summary_line(s).find("depth error 4.20 mm"), std::string::npos) << summary_line(s);
  // An empty summary (no view measured) says n/a for every mean.
  ModeSummary empty;
  empty.mode = "best";
  empty.psnr = empty.ssim = empty.coverage = nan;
  const std::string e = summary_line(empty);
  EXPECT_EQ(e.find("nan"), std::string::npos) << e;
  EXPECT_NE(e.find("PSNR       n/a  SSIM n/a  coverage n/a  (0 views)"), std::string::npos) << e;

  // report.md likewise, summary and depth table.
  EvalReport r;
  r.summary = {s, empty};
  r.summary[0].depth_mae = nan;
  const std::string md = report_markdown(r);
  EXPECT_EQ(md.find("nan"), std::string::npos) << md;
  EXPECT_NE(md.find("| default | n/a | n/a | 0.0000 | 1 |"), std::string::npos) << md;
}
