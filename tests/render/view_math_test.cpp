// Colour helpers of the render output (view_math.h).
#include <gtest/gtest.h>

#include "texel/core/srgb.h"
#include "texel/render/view_math.h"

using namespace texel;

// JPEG and BMP keep no alpha: the render is composited over the background in linear light, so a
// half-covered edge pixel is half foreground, half background, as the viewer's window shows it.
TEST(ViewMath, OverBackgroundBlendsEdgesInLinearLight) {
  ImageU8 rgba(3, 1, 4, 0);
  const uint8_t px[3][4] = {{200, 40, 40, 255}, {9, 9, 9, 0}, {255, 255, 255, 128}};
  for (int i = 0; i < 3; ++i)
    for (int c = 0; c < 4; ++c) rgba.data[size_t(4 * i + c)] = px[i][c];
  const Eigen::Vector3f red(1, 0, 0);
  const ImageU8 out = render::over_background(rgba, red);
  ASSERT_EQ(out.c, 3);
  EXPECT_EQ(out.data[0], 200);  // opaque: as rendered
  EXPECT_EQ(out.data[1], 40);
  EXPECT_EQ(out.data[3], 255);  // uncovered: the background
  EXPECT_EQ(out.data[4], 0);
  const float a = 128.0f / 255.0f;
  EXPECT_EQ(out.data[6], 255);                       // white over red, red channel
  EXPECT_EQ(out.data[7], linear_to_srgb8(a * 1.0f));  // white over red, green: a in linear light
  EXPECT_GT(out.data[7], 128);                       // brighter than an sRGB-space blend
}
