#pragma once
// A plain interleaved image: w x h pixels of c channels, row-major, row 0 at the top.
#include <cstdint>
#include <vector>

namespace texel {

template <typename T>
struct Image {
  int w = 0, h = 0, c = 0;
  std::vector<T> data;

  Image() = default;
  Image(int width, int height, int channels, T fill = T{})
      : w(width), h(height), c(channels), data(static_cast<size_t>(width) * height * channels, fill) {}
  bool empty() const { return data.empty(); }
  size_t index(int x, int y, int ch = 0) const { return (static_cast<size_t>(y) * w + x) * c + ch; }
  T& at(int x, int y, int ch = 0) { return data[index(x, y, ch)]; }
  const T& at(int x, int y, int ch = 0) const { return data[index(x, y, ch)]; }
  T* row(int y) { return data.data() + static_cast<size_t>(y) * w * c; }
  const T* row(int y) const { return data.data() + static_cast<size_t>(y) * w * c; }
};

using ImageU8 = Image<uint8_t>;
using ImageU16 = Image<uint16_t>;
using ImageF = Image<float>;

}  // namespace texel
