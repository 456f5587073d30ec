#pragma once
// `texel bench` (issue 5): where the time goes for one dataset on this machine: decoding,
// CPU tessellation, upload, GPU memory per scan, and frame time per mode and compositor,
// with each mode's ratio to `default` measured in the same run.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "texel/render/renderer.h"

namespace texel::eval {

struct BenchOptions {
  std::string view;            // "scan:K" / "test:K"; empty = test:0 when there are test views, else scan:0
  int width = 0, height = 0;   // frame size (0 = the view's; one given keeps the aspect ratio)
  static constexpr int kMaxFrames = 10000, kMaxWarmup = 1000;
  int frames = 20;             // timed frames per mode and compositor (the median is reported), 1..kMaxFrames
  int warmup = 2;              // untimed frames first (shader compilation, allocation), 0..kMaxWarmup
  std::vector<render::Mode> modes{render::Mode::Default, render::Mode::Best, render::Mode::Blend};
  render::RenderOptions render;  // everything but mode and compositor
  bool lod_compare = true;       // with LOD on: time every mode at full resolution too
  double dolly = 1;              // move the view back along its axis: distance to the scene centre x this
  std::filesystem::path json_out;  // where the caller writes the figures: refused up front if a dataset file
  void Check() const;
};

// Median of a non-empty sample.
double median(std::vector<double> v);

// Loads the dataset and measures. JSON:
//   {dataset, texel_version, gl_renderer, view, width, height, frames, scans,
//    load_ms, tessellate_ms, upload_ms, gpu_bytes: {total, per_scan: [..]},
//    default_frame_ms (only when --modes leaves default out: the ratios' denominator),
//    modes: {name: {frame_ms (the faster compositor), compositor (which), ratio_to_default,
//                   compositors: {name: frame_ms}, triangles, scans_drawn,
//                   lists: {frame_ms, nodes, nodes_per_pixel, bytes, bytes_per_pixel, max_fragments},
//                   not_run: {compositor: why}}},   (auto: a lists candidate over --list-budget or the GPU's
//                                                     memory is not timed; an explicit --compositor lists throws)
//    lod: {mode: {frame_ms, frame_ms_full, speedup, triangles, triangles_full, psnr_vs_full,
//                 psnr_gt, psnr_gt_full, cost_db}}}   (psnr_gt*: test views with ground truth at their size)
// Modes (and each mode's compositors) are in --modes' (and the timing's) order: ordered_json.
// xray always runs on the fragment lists: its one figure is under "lists", with the lists' figures.
// The other modes but best and blend draw without a compositor: their one figure is under "none".
nlohmann::ordered_json run_bench(const std::filesystem::path& dataset, const BenchOptions& opts);

// The JSON as a short human-readable table.
std::string format_bench(const nlohmann::ordered_json& j);

}  // namespace texel::eval
