#include "texel/io/dataset.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>

#include <spdlog/spdlog.h>

#include "texel/core/error.h"
#include "texel/core/lower_case.h"
#include "texel/io/atomic_file.h"
#include "texel/io/importers.h"

namespace fs = std::filesystem;

namespace texel {

const std::vector<Importer>& importers() {
  // Native first; source layouts after it. Each importer lives in io/import_<name>.cpp.
  static const std::vector<Importer> table = {
      {"native", detect_native, load_native},
      {"redwood", detect_redwood, load_redwood},
      {"7scenes", detect_7scenes, load_7scenes},
      {"tum", detect_tum, load_tum},
      {"stanford", detect_stanford, load_stanford},
      {"kitti", detect_kitti, load_kitti},
  };
  return table;
}

std::string detect_format(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) fail(path, "no such file or folder");
  if (fs::is_regular_file(path, ec)) {
    // The ground-truth views: read as the scans, eval would score them against themselves.
    if (path.filename() == "transforms_test.json")
      fail(path, "holds the test views (ground truth for eval), not the scans: pass the dataset's folder or its transforms.json");
    if (path.extension() == ".json") return "native";
    fail(path, "expected a dataset folder or a transforms.json file");
  }
  for (const auto& imp : importers())
    if (imp.detect(path)) return imp.name;
  explain_stanford(path);
  fail(path, "no dataset found (expected transforms.json, or a Redwood, 7-Scenes, TUM, Stanford or KITTI layout)");
}

namespace {

// A range grid under 2x2 has no cell: the scan loads and keeps its index (for --view,
// --exclude-scan) but contributes no triangles; one warning each. None usable is an error.
void check_tessellable(const TexelModel& m, const fs::path& path) {
  const bool any = std::any_of(m.scans.begin(), m.scans.end(), [](const TexelImage& s) { return s.tessellable(); });
  if (!any)
    failf(path, "no scan can be tessellated: every range grid is under 2 samples wide or high ({} is {}x{})",
          (m.scans[0].depth_path.empty() ? fs::path(m.scans[0].name) : m.scans[0].depth_path).filename().string(),
          m.scans[0].grid.w, m.scans[0].grid.h);
  for (const TexelImage& s : m.scans)
    if (!s.tessellable())
      spdlog::warn("{}: range grid {}x{} is too small to tessellate (at least 2x2 needed): the scan contributes no triangles",
                   (s.depth_path.empty() ? fs::path(s.name) : s.depth_path).string(), s.grid.w, s.grid.h);
}

// A scan without a single valid depth sample contributes nothing: one warning each, naming its
// depth file (and the loader's reason, when it knows one); a dataset where no scan has one cannot
// show anything: one error line, with the first scan's reason rather than a warning per scan.
void check_has_returns(const TexelModel& m, const fs::path& path) {
  const auto has_returns = [](const TexelImage& s) {
    return std::any_of(s.range.begin(), s.range.end(), [](float r) { return is_return(r); });
  };
  const auto where = [](const TexelImage& s) { return (s.depth_path.empty() ? fs::path(s.name) : s.depth_path).string(); };
  if (std::none_of(m.scans.begin(), m.scans.end(), has_returns)) {
    const auto told = std::find_if(m.scans.begin(), m.scans.end(), [](const TexelImage& s) { return !s.no_returns_reason.empty(); });
    if (told == m.scans.end()) fail(path, "no scan has a valid depth sample");
    failf(path, "no scan has a valid depth sample: {}: {}", where(*told), told->no_returns_reason);
  }
  for (const TexelImage& s : m.scans)
    if (!has_returns(s))
      spdlog::warn("{}: {}: the scan contributes nothing", where(s),
                   s.no_returns_reason.empty() ? "no valid depth sample (every value is 0, invalid or masked)"
                                               : s.no_returns_reason);
}

// Every importer's poses and ranges must keep the points within float range of the origin: a
// pose of 1e300 m would become inf in the float parts (tessellation, the GPU's offsets) and draw
// nothing. Read from m.bounds (TexelModel::finalize, which already visits every point); the scans
// are searched only to name the one at fault.
void check_world_extent(const TexelModel& m, const fs::path& path) {
  double widest = m.bounds.reach();
  for (const TexelImage& s : m.scans) widest = std::max(widest, s.sensor_origin().cwiseAbs().maxCoeff());
  if (!(widest <= kMaxWorldCoordinate)) {
    for (const TexelImage& s : m.scans) {
      float far = 0;
      for (float r : s.range)
        if (is_return(r)) far = std::max(far, r);
      const double reach = s.sensor_origin().cwiseAbs().maxCoeff() + static_cast<double>(far);
      if (!(reach <= kMaxWorldCoordinate))
        failf(s.depth_path.empty() ? path / s.name : s.depth_path,
              "points reach {:.3g} m from the origin (sensor at {:.3g} m, ranges up to {:.3g} m), {}",
              reach, s.sensor_origin().cwiseAbs().maxCoeff(), far, beyond_world());
    }
    failf(path, "points reach {:.3g} m from the origin, {}", widest, beyond_world());
  }
  // Far from the origin (UTM's 5e6 m) the renderer stays exact: its GPU coordinates are offsets
  // from the model's centre (GpuScans::render_origin). The PLY export's float vertices are not.
}

// The range noise is in metres (FORMAT.md range_noise, default 2 mm + 1.5 mm/m^2). A dataset in
// other units (millimetres: ranges of 3000) makes it absurd, 13.5 "m" at r = 3000, and then range
// compliance lets every fragment through and register's gates span the room: said once, with the
// first such scan. Half the range: a real lidar reaches it with the default model only beyond 330 m.
void check_noise_scale(const TexelModel& m) {
  size_t odd = 0;
  const TexelImage* first = nullptr;
  double first_r = 0, first_sigma = 0;
  for (const TexelImage& s : m.scans) {
    std::vector<float> r;
    for (float v : s.range)
      if (is_return(v)) r.push_back(v);
    if (r.empty()) continue;
    std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
    const double median = r[r.size() / 2], sigma = s.noise.sensor(median);
    if (!(sigma > 0.5 * median)) continue;
    if (!first) first = &s, first_r = median, first_sigma = sigma;
    ++odd;
  }
  if (!first) return;
  spdlog::warn("{}: its range noise (sigma0 {:.3g}, sigma1 {:.3g}) is {:.3g} at its median range {:.3g}, {:.3g} % of the "
               "range{}: are the depths and poses in metres, and range_noise too (FORMAT.md)? If so, give this sensor's "
               "range_noise: range compliance and register weigh by it",
               first->depth_path.empty() ? first->name : first->depth_path.string(), first->noise.sigma0,
               first->noise.sigma1, first_sigma, first_r, 100 * first_sigma / first_r,
               odd > 1 ? fmt::format(" (and {} more scans)", odd - 1) : "");
}

// A colour lens whose distortion folds inside its image (a strong barrel k1) has no ray for the
// pixels beyond the fold: the scan's points that project there get no colour and are not drawn
// (scan_has_color). Said once, with the first such scan (synth refuses such a --distortion).
void check_color_lens_fold(const TexelModel& m) {
  size_t folded = 0;
  const TexelImage* first = nullptr;
  for (const TexelImage& s : m.scans) {
    if (!s.color_intrinsics.border_pixel_without_ray()) continue;
    if (!first) first = &s;
    ++folded;
  }
  if (!first) return;
  const Distortion& d = first->color_intrinsics.distortion;
  spdlog::warn("{}: its colour lens (k1 {:g}, k2 {:g}, p1 {:g}, p2 {:g}, k3 {:g}, k4 {:g}) folds inside its {}x{} image{}: "
               "the points that project beyond the fold get no colour and are not drawn",
               first->color_path.empty() ? first->name : first->color_path.string(), d.k1, d.k2, d.p1, d.p2, d.k3, d.k4,
               first->color_intrinsics.w, first->color_intrinsics.h,
               folded > 1 ? fmt::format(" (and {} more scans)", folded - 1) : "");
}

}  // namespace

void check_output_not_input(const TexelModel& model, const fs::path& out, const std::string& option) {
  check_outputs_not_input(model, {out}, option);
}

// The metadata files each layout reads at the top of its folder (the scans' own files are on the
// model): only these, so that a file texel wrote there earlier (an exported PLY, bench's JSON) is
// not mistaken for an input. A native dataset's true_poses.json (synth writes it, register reads
// it, convert and register carry it along) is one of its files too.
bool is_metadata_of(const std::string& format, const fs::path& file) {
  const std::string ext = lower_extension(file);
  const std::string name = file.filename().string();
  if (format == "native")
    return name == "transforms.json" || name == "transforms_train.json" || name == "transforms_test.json" ||
           name == "true_poses.json";
  if (format == "redwood") return ext == ".log" || ext == ".json" || ext == ".match" || ext == ".txt";
  if (format == "7scenes" || format == "tum") return ext == ".txt";
  if (format == "stanford") return ext == ".conf";
  return false;  // kitti: calib/ and the frames, all on the model or below the top
}

namespace {

// Every file the model was read from (check_output_not_input).
std::vector<fs::path> input_files(const TexelModel& model) {
  std::vector<fs::path> inputs;
  for (const TexelImage& s : model.scans)
    for (const fs::path* p : {&s.color_path, &s.depth_path, &s.mask_path})
      if (!p->empty()) inputs.push_back(*p);
  for (const CameraView& v : model.test_views)
    for (const fs::path* p : {&v.color_path, &v.depth_path, &v.mask_path})
      if (!p->empty()) inputs.push_back(*p);
  std::error_code ec;
  const fs::path root = fs::is_directory(model.root, ec) ? model.root : model.root.parent_path();
  for (fs::directory_iterator it(root.empty() ? fs::path(".") : root, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code type_ec;
    if (it->is_regular_file(type_ec) && is_metadata_of(model.source_format, it->path())) inputs.push_back(it->path());
  }
  return inputs;
}

}  // namespace

void check_outputs_not_input(const TexelModel& model, const std::vector<fs::path>& outs, const std::string& option) {
  // An output that does not exist yet replaces nothing: most calls end here, before any listing.
  std::vector<std::pair<fs::path, fs::path>> existing;  // (as given, resolved)
  for (const fs::path& out : outs) {
    std::error_code ec;
    if (out.empty() || out == "-" || !fs::exists(out, ec)) continue;
    if (fs::path r = canonical_output(out); !r.empty()) existing.emplace_back(out, std::move(r));
  }
  if (existing.empty()) return;
  std::map<fs::path, fs::path> by_resolved;
  for (const fs::path& in : input_files(model))
    if (fs::path r = canonical_output(in); !r.empty()) by_resolved.emplace(std::move(r), in);
  for (const auto& [out, resolved] : existing)
    if (const auto it = by_resolved.find(resolved); it != by_resolved.end())
      failf(out, "{} names a file of the dataset it reads{}; it would be replaced: choose another name", option,
            it->second == out ? std::string() : " (" + it->second.string() + ")");
}

void check_output_folder_not_input(const TexelModel& model, const fs::path& out) {
  std::error_code ec;
  if (out.empty() || !fs::is_directory(out, ec)) return;  // a new folder replaces nothing
  const fs::path folder = canonical_output(out);
  if (folder.empty()) return;
  for (const fs::path& in : input_files(model)) {
    if (const fs::path r = canonical_output(in); !r.empty() && is_within(r, folder))
      failf(out, "holds {}, a file of the dataset it reads; it would be replaced: choose another folder", in.string());
  }
}

TexelModel load_dataset(const fs::path& path, const LoadOptions& opts) {
  const std::string fmt = detect_format(path);
  if (opts.trajectory && fmt != "redwood")
    failf(path, "--trajectory applies to Redwood / Open3D layouts only, and this is a {} dataset", fmt);
  for (const auto& imp : importers())
    if (imp.name == fmt) {
      TexelModel m = imp.load(path, opts);
      m.source_format = fmt;
      if (m.scans.empty()) fail(path, "dataset has no scans");
      check_tessellable(m, path);
      check_has_returns(m, path);
      m.finalize();
      check_world_extent(m, path);
      check_noise_scale(m);
      check_color_lens_fold(m);
      return m;
    }
  fail(path, "unknown format " + fmt);
}

Intrinsics coaxial_depth_intrinsics(const TexelImage& s, int dw, int dh, bool* warned) {
  Intrinsics k = s.color_intrinsics.scaled_to(dw, dh);
  k.distortion = {};
  const double aspect_d = double(dw) / dh, aspect_c = double(s.color.w) / s.color.h;
  if ((!warned || !*warned) && dw >= 2 && dh >= 2 && std::abs(aspect_d / aspect_c - 1) > 0.01) {
    spdlog::warn("{}: depth is {}x{} and colour {}x{} (different shapes) and there are no depth_intrinsics: "
                 "taken as the same field, scaled unevenly{}",
                 s.depth_path.string(), dw, dh, s.color.w, s.color.h, warned ? " (other frames are not named)" : "");
    if (warned) *warned = true;
  }
  return k;
}

void fill_pinhole_scan(TexelImage& scan, const ImageF& depth, DepthType type, const Intrinsics& k) {
  scan.grid.model = DepthModel::Pinhole;
  scan.grid.w = depth.w;
  scan.grid.h = depth.h;
  scan.grid.pinhole = k;
  scan.grid.pinhole.w = depth.w;
  scan.grid.pinhole.h = depth.h;
  scan.source_depth_type = type;
  scan.range.assign(static_cast<size_t>(depth.w) * depth.h, 0.0f);
  for (int v = 0; v < depth.h; ++v)
    for (int u = 0; u < depth.w; ++u) {
      const float d = depth.at(u, v);
      if (!is_return(d)) continue;
      scan.range[scan.index(u, v)] =
          type == DepthType::Z ? static_cast<float>(z_to_range(scan.grid.pinhole, u, v, d)) : d;
    }
  scan.finalize();
}

}  // namespace texel
