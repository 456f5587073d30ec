#include "texel/synth/procedural_texture.h"

#include <algorithm>
#include <cmath>

namespace texel::synth {

namespace {

using Rgb = Eigen::Vector3d;

// Integer hash (fixed, platform independent) -> [0, 1).
double hash01(int x, int y, int salt) {
  uint32_t h = static_cast<uint32_t>(x) * 0x8da6b343u ^ static_cast<uint32_t>(y) * 0xd8163841u ^
               static_cast<uint32_t>(salt) * 0xcb1ab31fu;
  h ^= h >> 15;
  h *= 0x2c1b3c6du;
  h ^= h >> 12;
  h *= 0x297a2d39u;
  h ^= h >> 15;
  return (h >> 8) * (1.0 / 16777216.0);
}

Rgb mix(const Rgb& a, const Rgb& b, double t) { return a + (b - a) * t; }

// Each pattern maps texture coordinates (s, t) in [0, 1) to an sRGB colour in [0, 1].
// Periods are integers per tile so that the texture repeats without seams.
Rgb pattern_color(Pattern p, double s, double t) {
  constexpr double kPi = 3.14159265358979323846;
  switch (p) {
    case Pattern::Parquet: {  // 8x8 planks, alternating grain direction, per-plank tint
      const int i = static_cast<int>(s * 8), j = static_cast<int>(t * 8);
      const double fs = s * 8 - i, ft = t * 8 - j;
      const double along = ((i + j) % 2) ? fs : ft;
      const double grain = 0.5 + 0.5 * std::sin(2 * kPi * (along * 12 + 0.3 * std::sin(2 * kPi * (((i + j) % 2) ? ft : fs))));
      const double tint = hash01(i, j, 1);
      Rgb c = mix(Rgb(0.55, 0.35, 0.18), Rgb(0.80, 0.60, 0.35), tint);
      c = mix(c * 0.7, c, grain);
      const double edge = std::min(std::min(fs, 1 - fs), std::min(ft, 1 - ft));
      return edge < 0.03 ? Rgb(0.15, 0.09, 0.05) : c;
    }
    case Pattern::Bricks: {  // 8 rows of 4 bricks, offset every other row, mortar lines
      const int row = static_cast<int>(t * 8);
      const double off = (row % 2) ? 0.5 : 0.0;
      const double u = s * 4 + off;
      const int col = static_cast<int>(std::floor(u)) % 4;
      const double fu = u - std::floor(u), fv = t * 8 - row;
      if (fu < 0.04 || fv < 0.08) return Rgb(0.85, 0.83, 0.78);
      const double h = hash01(col, row, 2);
      return mix(Rgb(0.62, 0.18, 0.12), Rgb(0.85, 0.42, 0.22), h) * (0.85 + 0.15 * hash01(static_cast<int>(s * 64), static_cast<int>(t * 64), 3));
    }
    case Pattern::Dots: {  // 12x12 grid of dots in two blues on cream
      const double u = s * 12, v = t * 12;
      const int i = static_cast<int>(u), j = static_cast<int>(v);
      const double dx = u - i - 0.5, dy = v - j - 0.5;
      const double r = std::sqrt(dx * dx + dy * dy);
      if (r < 0.32) return ((i + j) % 3) ? Rgb(0.10, 0.25, 0.70) : Rgb(0.20, 0.60, 0.85);
      return Rgb(0.93, 0.90, 0.80);
    }
    case Pattern::Mosaic: {  // 16x16 cells of hashed saturated colours
      const int i = static_cast<int>(s * 16), j = static_cast<int>(t * 16);
      const double h = hash01(i, j, 4) * 6;
      const Rgb hue(std::clamp(std::abs(h - 3) - 1, 0.0, 1.0), std::clamp(2 - std::abs(h - 2), 0.0, 1.0),
                    std::clamp(2 - std::abs(h - 4), 0.0, 1.0));
      return mix(Rgb(0.95, 0.95, 0.95), hue, 0.5 + 0.5 * hash01(i, j, 5));
    }
    case Pattern::Stripes: {  // diagonal stripes cycling through four colours
      const double d = (s + t) * 8;
      const int k = static_cast<int>(std::floor(d * 2)) % 4;
      static const Rgb kColors[4] = {{0.95, 0.80, 0.10}, {0.10, 0.10, 0.12}, {0.90, 0.35, 0.10}, {0.95, 0.95, 0.90}};
      return kColors[(k + 4) % 4];
    }
    case Pattern::Globe: {  // meridians and parallels on a red/yellow checker
      const int i = static_cast<int>(s * 24), j = static_cast<int>(t * 12);
      const double fs = s * 24 - i, ft = t * 12 - j;
      if (fs < 0.08 || ft < 0.08) return Rgb(0.05, 0.05, 0.05);
      return ((i + j) % 2) ? Rgb(0.90, 0.15, 0.15) : Rgb(0.98, 0.85, 0.20);
    }
    case Pattern::Zigzag: {  // green/white chevrons
      const double u = s * 10, v = t * 10;
      const double tri = std::abs(u - std::floor(u) - 0.5);
      const int band = static_cast<int>(std::floor(v * 2 + tri * 2));
      return (band % 2) ? Rgb(0.10, 0.55, 0.25) : Rgb(0.92, 0.96, 0.90);
    }
    case Pattern::Bands: {  // red/white bands (a surveying pole), along t
      return (static_cast<int>(t * 10) % 2) ? Rgb(0.85, 0.10, 0.10) : Rgb(0.97, 0.97, 0.97);
    }
    case Pattern::Checker: {  // fine black/white checker
      const int i = static_cast<int>(s * 16), j = static_cast<int>(t * 16);
      return ((i + j) % 2) ? Rgb(0.05, 0.05, 0.05) : Rgb(0.95, 0.95, 0.95);
    }
  }
  return Rgb(1, 0, 1);
}

}  // namespace

Texture make_pattern_texture(Pattern pattern, int size) {
  Texture tex;
  tex.rgba = ImageU8(size, size, 4, 255);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const Rgb c = pattern_color(pattern, (x + 0.5) / size, (y + 0.5) / size);
      for (int ch = 0; ch < 3; ++ch)
        tex.rgba.at(x, y, ch) = static_cast<uint8_t>(std::lround(std::clamp(c[ch], 0.0, 1.0) * 255));
    }
  return tex;
}

}  // namespace texel::synth
