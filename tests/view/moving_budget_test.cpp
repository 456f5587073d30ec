#include "texel/view/moving_budget.h"

#include <gtest/gtest.h>

#include <algorithm>

using texel::view::kMinMovingScale;
using texel::view::kMinMovingScans;
using texel::view::MovingBudget;

namespace {

// A frame model: fixed cost, plus pixels (scale^2) and scans (min(limit, all)).
struct Scene {
  double fixed_ms, pixel_ms, scan_ms;
  int scans;
  int drawn(const MovingBudget& b) const { return b.max_scans() > 0 ? std::min(b.max_scans(), scans) : scans; }
  double ms(const MovingBudget& b) const {
    return fixed_ms + pixel_ms * b.scale() * b.scale() + scan_ms * drawn(b);
  }
};

void run(MovingBudget& b, const Scene& s, int frames) {
  for (int i = 0; i < frames; ++i) b.update(s.ms(b), s.drawn(b));
}

}  // namespace

TEST(MovingBudget, ResolutionSettlesNearTheTarget) {
  MovingBudget b(0.5, 66);
  const Scene s{5, 400, 2, 5};  // 115 ms at scale 0.5: resolution alone can reach 66 ms
  run(b, s, 30);
  EXPECT_LT(b.scale(), 0.5);
  EXPECT_GT(b.scale(), kMinMovingScale);
  EXPECT_EQ(b.max_scans(), 0) << "scans go only once resolution is at its floor";
  EXPECT_NEAR(s.ms(b), 66, 66 * 0.1);
}

TEST(MovingBudget, ScansGoOnlyAtTheResolutionFloorAndNotBelowTwo) {
  MovingBudget b(0.5, 66);
  Scene s{10, 100, 30, 5};  // geometry-bound: 164 ms at the floor with all five scans
  int last_scans = 0;
  for (int i = 0; i < 40; ++i) {
    const double scale_before = b.scale();
    b.update(s.ms(b), s.drawn(b));
    if (b.max_scans() > 0 && last_scans == 0) {
      EXPECT_LE(scale_before, kMinMovingScale * 1.0001);
    }
    last_scans = b.max_scans();
  }
  EXPECT_DOUBLE_EQ(b.scale(), kMinMovingScale);
  EXPECT_EQ(b.max_scans(), kMinMovingScans);  // 70 ms with two: still over, but no fewer
  s.scan_ms = 15;                             // cheaper scans: 3 fit (59 ms), 4 would not (74 ms)
  run(b, s, 20);
  EXPECT_EQ(b.max_scans(), 3);
  EXPECT_DOUBLE_EQ(b.scale(), kMinMovingScale);
}

TEST(MovingBudget, ScansComeBackBeforeResolution) {
  MovingBudget b(0.5, 66);
  Scene s{10, 100, 30, 5};
  run(b, s, 20);
  ASSERT_GT(b.max_scans(), 0);
  s.scan_ms = 1;  // the scene got cheap (e.g. the camera looks at less)
  bool scale_grew_with_scans_limited = false;
  for (int i = 0; i < 40; ++i) {
    const double scale_before = b.scale();
    const int scans_before = b.max_scans();
    b.update(s.ms(b), s.drawn(b));
    if (b.scale() > scale_before && scans_before > 0) scale_grew_with_scans_limited = true;
  }
  EXPECT_FALSE(scale_grew_with_scans_limited);
  EXPECT_EQ(b.max_scans(), 0);
  EXPECT_DOUBLE_EQ(b.scale(), 0.5);  // 42 ms at full moving scale
}

TEST(MovingBudget, ZeroTargetKeepsTheFixedScaleAndAllScans) {
  MovingBudget b(0.4, 0);
  run(b, Scene{10, 100, 300, 8}, 20);
  EXPECT_DOUBLE_EQ(b.scale(), 0.4);
  EXPECT_EQ(b.max_scans(), 0);
}
