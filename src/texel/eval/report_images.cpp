#include "texel/eval/report_images.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "texel/core/error.h"

namespace texel::eval {
namespace {

cv::Mat as_mat(const ImageU8& img) {
  return cv::Mat(img.h, img.w, CV_8UC(img.c), const_cast<uint8_t*>(img.data.data()));
}

ImageU8 from_mat(const cv::Mat& m) {
  ImageU8 out(m.cols, m.rows, m.channels());
  cv::Mat dst(m.rows, m.cols, m.type(), out.data.data());
  m.copyTo(dst);
  return out;
}

}  // namespace

ImageU8 error_heatmap(const ImageU8& a, const ImageU8& b, const ImageU8& mask) {
  TEXEL_CHECK(a.w == b.w && a.h == b.h && a.c == 3 && b.c == 3, "heat-map inputs must be RGB of one size");
  TEXEL_CHECK(mask.w == a.w && mask.h == a.h && mask.c == 1, "heat-map mask size");
  cv::Mat err(a.h, a.w, CV_8UC1);
  for (int y = 0; y < a.h; ++y)
    for (int x = 0; x < a.w; ++x) {
      double e = 0;
      for (int c = 0; c < 3; ++c) e += std::abs(int(a.at(x, y, c)) - int(b.at(x, y, c)));
      err.at<uint8_t>(y, x) = static_cast<uint8_t>(std::lround(std::min(1.0, e / 3 / kHeatmapMaxError) * 255));
    }
  cv::Mat bgr, rgb;
  cv::applyColorMap(err, bgr, cv::COLORMAP_INFERNO);
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  ImageU8 out = from_mat(rgb);
  for (int y = 0; y < a.h; ++y)
    for (int x = 0; x < a.w; ++x)
      if (!mask.at(x, y))
        for (int c = 0; c < 3; ++c) out.at(x, y, c) = 48;
  return out;
}

ImageU8 side_by_side(const std::vector<std::pair<std::string, ImageU8>>& panels) {
  TEXEL_CHECK(!panels.empty(), "side_by_side needs panels");
  const int w = panels[0].second.w, h = panels[0].second.h;
  // The label strip scales with the panel so labels stay legible on large and small views.
  const double scale = std::clamp(w / 640.0, 0.35, 1.0);
  const int strip = static_cast<int>(std::lround(30 * scale)) + 4, gap = 4;
  const int n = static_cast<int>(panels.size());
  cv::Mat canvas(h + strip, n * w + (n - 1) * gap, CV_8UC3, cv::Scalar(24, 24, 24));
  for (int i = 0; i < n; ++i) {
    const ImageU8& p = panels[i].second;
    TEXEL_CHECK(p.w == w && p.h == h && p.c == 3, "side_by_side panels must be RGB of one size");
    const int x0 = i * (w + gap);
    as_mat(p).copyTo(canvas(cv::Rect(x0, strip, w, h)));
    cv::putText(canvas, panels[i].first, cv::Point(x0 + 4, strip - static_cast<int>(8 * scale) - 2),
                cv::FONT_HERSHEY_SIMPLEX, 0.6 * scale, cv::Scalar(235, 235, 235), 1, cv::LINE_AA);
  }
  return from_mat(canvas);
}

}  // namespace texel::eval
