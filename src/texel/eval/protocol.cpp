#include "texel/eval/protocol.h"

#include <cmath>

#include <fmt/format.h>

#include "texel/core/plural.h"
#include "texel/core/camera.h"
#include "texel/core/error.h"
#include "texel/core/log.h"
#include "texel/eval/metrics.h"
#include "texel/io/image_io.h"

namespace texel::eval {

const char* to_string(Protocol p) { return p == Protocol::TestViews ? "test-views" : "leave-one-out"; }

std::optional<Protocol> parse_protocol(const std::string& s) {
  if (s == "test-views") return Protocol::TestViews;
  if (s == "leave-one-out") return Protocol::LeaveOneOut;
  return std::nullopt;
}

Protocol default_protocol(const TexelModel& model) {
  // A test file whose frames are empty is valid (synth --test-views 0 writes one), but the
  // measurement it leads to is another one: say so.
  std::error_code ec;
  if (model.test_views.empty() && !model.root.empty() && std::filesystem::exists(model.root / "transforms_test.json", ec))
    spdlog::warn("{}: transforms_test.json has no test views: evaluating leave-one-out",
                 model.root.string());
  return model.test_views.empty() ? Protocol::LeaveOneOut : Protocol::TestViews;
}

std::vector<EvalCase> make_cases(const TexelModel& model, Protocol protocol, int every) {
  if (every < 1) throw Error(fmt::format("--every must be >= 1, got {}", every));
  std::vector<EvalCase> cases;
  if (protocol == Protocol::TestViews) {
    if (model.test_views.empty())
      fail(model.root, "the test-views protocol needs ground-truth views (transforms_test.json); use leave-one-out");
    for (size_t i = 0; i < model.test_views.size(); i += every) {
      const CameraView& v = model.test_views[i];
      cases.push_back({fmt::format("test:{} {}", i, v.name), v, {}, std::filesystem::absolute(v.color_path)});
    }
  } else {
    if (model.scans.size() < 2) fail(model.root, "leave-one-out needs at least two scans");
    // A scan without a colour image of its own (a range-only capture gets a grey placeholder) has
    // nothing to be compared with: it is not a case.
    size_t without = 0;
    for (size_t k = 0; k < model.scans.size(); k += every) {
      const TexelImage& s = model.scans[k];
      if (s.color_path.empty() || s.color_placeholder) {
        ++without;
        continue;
      }
      cases.push_back({fmt::format("scan:{} {}", k, s.name), model.scan_view(k), {static_cast<int>(k)},
                       std::filesystem::absolute(s.color_path)});
    }
    if (cases.empty())
      fail(model.root, "leave-one-out compares renders with each scan's colour image, and these scans have none "
                       "(range only: a grey placeholder); nothing to evaluate");
    if (without)
      spdlog::warn("eval: {} no colour image of {} own and {} not evaluated", counted(without, "scan") + (without == 1 ? " has" : " have"),
                   without == 1 ? "its" : "their", without == 1 ? "is" : "are");
  }
  return cases;
}

ImageU8 scan_footprint_mask(const TexelImage& scan) {
  const int w = scan.color.w, h = scan.color.h;
  ImageU8 mask(w, h, 1, 0);
  // One range sample covers about (w / w_d) x (h / h_d) colour pixels.
  const int bx = std::max(1, static_cast<int>(std::ceil(double(w) / scan.grid.w - 1e-9)));
  const int by = std::max(1, static_cast<int>(std::ceil(double(h) / scan.grid.h - 1e-9)));
  for (int v = 0; v < scan.grid.h; ++v)
    for (int u = 0; u < scan.grid.w; ++u) {
      if (!scan.valid(u, v)) continue;
      const auto px = scan.color_pixel(scan.point_sensor(u, v));
      if (!px) continue;
      // The block's top-left pixel: a block of n pixels centred on the projection (a sample at
      // pixel centre u + 0.5 with n = 1 marks pixel u).
      const long x0 = std::lround(px->x() - bx / 2.0), y0 = std::lround(px->y() - by / 2.0);
      for (long y = std::max(0L, y0); y < std::min<long>(h, y0 + by); ++y)
        for (long x = std::max(0L, x0); x < std::min<long>(w, x0 + bx); ++x) mask.at(int(x), int(y)) = 255;
    }
  return mask;
}

GroundTruth load_ground_truth(const TexelModel& model, Protocol protocol, const EvalCase& c) {
  GroundTruth gt;
  const Intrinsics& k = c.view.intrinsics;
  if (protocol == Protocol::TestViews) {
    const ImageU8 rgba = load_color(c.view.color_path, true);
    if (rgba.w != k.w || rgba.h != k.h)
      failf(c.view.color_path, "ground truth is {}x{} but the view's intrinsics are {}x{}", rgba.w, rgba.h, k.w, k.h);
    gt.rgb = composite_on_black(rgba);
    gt.mask = alpha_mask(rgba);
    if (!c.view.mask_path.empty()) {
      const ImageU8 m = load_mask(c.view.mask_path);
      if (m.w != k.w || m.h != k.h) failf(c.view.mask_path, "mask is {}x{} but the view is {}x{}", m.w, m.h, k.w, k.h);
      for (size_t i = 0; i < gt.mask.data.size(); ++i)
        if (!m.data[i]) gt.mask.data[i] = 0;
    }
    if (!c.view.depth_path.empty()) {
      DepthImage d = load_depth(c.view.depth_path, c.view.depth_scale);
      if (d.values.w != k.w || d.values.h != k.h)
        failf(c.view.depth_path, "ground-truth depth is {}x{} but the view is {}x{}", d.values.w, d.values.h, k.w, k.h);
      gt.z = std::move(d.values);
      const double fold = k.distortion.fold_radius();
      size_t valid = 0;
      for (int v = 0; v < k.h; ++v)
        for (int u = 0; u < k.w; ++u) {
          float& z = gt.z.at(u, v);
          if (!is_return(z)) {
            z = 0;
            continue;
          }
          ++valid;
          if (c.view.depth_type != DepthType::Range) continue;
          // Along the pixel's own ray: through the lens where the view has one.
          Vec2d xy((u + 0.5 - k.cx) / k.fx, (v + 0.5 - k.cy) / k.fy);
          if (k.distortion.any()) {
            const auto und = k.distortion.undistort(xy, fold);
            if (!und) {
              z = 0;
              --valid;
              continue;
            }
            xy = *und;
          }
          z = static_cast<float>(z / std::sqrt(1 + xy.squaredNorm()));
        }
      // Said once here rather than shown as a missing row of the depth table.
      if (valid == 0) {
        spdlog::warn("{}: the ground-truth depth has no valid value (every one is 0, negative, not finite or beyond range "
                     "once scaled): the view's depth is not measured", c.view.depth_path.string());
        gt.z = ImageF();
      }
    }
  } else {
    TEXEL_CHECK(c.exclude.size() == 1, "leave-one-out case without its scan");
    const TexelImage& s = model.scans.at(static_cast<size_t>(c.exclude[0]));
    if (s.color.w != k.w || s.color.h != k.h)
      failf(s.color_path, "colour image is {}x{} but its intrinsics are {}x{}", s.color.w, s.color.h, k.w, k.h);
    gt.rgb = composite_on_black(s.color);
    gt.mask = scan_footprint_mask(s);
  }
  return gt;
}

std::string case_slug(const std::string& name) {
  std::string out;
  for (char ch : name) {
    const bool keep = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '-' ||
                      ch == '.';
    if (ch == ':') continue;
    if (keep) out += ch;
    else if (!out.empty() && out.back() != '_') out += '_';
  }
  while (!out.empty() && (out.back() == '_' || out.back() == '.')) out.pop_back();
  return out.empty() ? "view" : out;
}

}  // namespace texel::eval
