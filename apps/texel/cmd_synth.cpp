// texel synth: synthetic texel images with ground-truth views (texel/synth/synthesize.h).
#include <cmath>
#include <cstdio>
#include <sstream>

#include <spdlog/spdlog.h>

#include "commands.h"
#include "texel/core/error.h"
#include "texel/gpu/context.h"
#include "texel/io/atomic_file.h"
#include "texel/synth/synthesize.h"

namespace texel::app {

namespace {

// "WxH" -> (w, h).
void parse_size(const std::string& flag, const std::string& s, int& w, int& h) {
  char x = 0, extra = 0;
  std::istringstream in(s);
  if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || (in >> extra))
    throw Error(fmt::format("{} expects WxH (e.g. 320x240), got '{}'", flag, s));
}

// "a,b,c" -> n numbers (n_min..n_max of them).
std::vector<double> parse_numbers(const std::string& flag, const std::string& s, size_t n_min, size_t n_max,
                                  const char* form) {
  std::vector<double> v;
  std::istringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    size_t used = 0;
    double d = 0;
    try {
      d = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) throw Error(fmt::format("{} expects {}, got '{}'", flag, form, s));
    v.push_back(d);
  }
  if (v.size() < n_min || v.size() > n_max) throw Error(fmt::format("{} expects {}, got '{}'", flag, form, s));
  return v;
}

}  // namespace

Runner add_synth(CLI::App& app, Global&) {
  struct Opts {
    synth::SynthOptions s;
    std::string out, scene, color_size, test_size, depth_size, depth_type = "range", depth_format = "exr", noise, pose_error, distortion,
        pose_error_scans, poses = "ring", radius, look_at;
    double height = 0;
    bool has_height = false;
  };
  auto o = std::make_shared<Opts>();
  const synth::SynthOptions d;
  app.add_option("--out", o->out, "Output dataset folder (replaced atomically)")->required();
  app.add_option("--scene", o->scene, "glTF / GLB / OBJ file or a folder holding one (default: built-in room corner)")->check(non_empty());
  app.add_option("--seed", o->s.seed, "Random seed: noise, dropout, cap poses, pose error")
      ->check(non_negative())
      ->capture_default_str();
  CLI::Option* scans_opt = app.add_option("--scans", o->s.scans, "Number of texel images (a pose file: its frame count)")->capture_default_str();
  app.add_option("--test-views", o->s.test_views, "Number of ground-truth views between the scans")->capture_default_str();
  app.add_option("--color-size", o->color_size, fmt::format("EO camera image size WxH [{}x{}]", d.color_w, d.color_h));
  app.add_option("--test-size", o->test_size, "Ground-truth view size WxH: the colour camera's vertical field of view and square pixels [the colour size]");
  app.add_option("--fov", o->s.fov_x_deg, "EO camera horizontal field of view, degrees")->capture_default_str();
  app.add_option("--distortion", o->distortion,
                 "EO lens distortion K1,K2[,P1,P2[,K3[,K4]]] (OpenCV's order; K4 multiplies r^8 as in FORMAT.md) for "
                 "the scans' and test views' images; the ladar stays pinhole [none]");
  app.add_option("--supersample", o->s.supersample, "EO anti-aliasing: K x K samples per pixel")->capture_default_str();
  app.add_option("--depth-size", o->depth_size, fmt::format("Ladar grid size WxH, co-axial [{}x{}]", d.depth_w, d.depth_h));
  app.add_option("--depth-type", o->depth_type, "Depth files hold 'range' (along the ray) or 'z'")->capture_default_str();
  app.add_option("--depth-format", o->depth_format, "Depth files: 'exr' (float metres) or 'png16'")->capture_default_str();
  CLI::Option* unit_opt = app.add_option("--depth-unit", o->s.depth_unit,
                 "Metres per 16-bit PNG depth unit. Refused when a scan's depth exceeds 65534 units, or when the rounding "
                 "error (unit / sqrt(12)) exceeds both the range noise and 0.1% of the depth at the nearest return")
      ->capture_default_str();
  app.add_option("--noise", o->noise,
                 fmt::format("Range noise SIGMA0,SIGMA1: sigma = SIGMA0 + SIGMA1 r^2, metres [{},{}]", d.ladar.sigma0, d.ladar.sigma1));
  app.add_option("--beam", o->s.ladar.beam_sigma, "Gaussian beam footprint sigma, ladar pixels (0 = exact rays)")->capture_default_str();
  app.add_option("--dropout", o->s.ladar.dropout, "Probability that a return is lost")->capture_default_str();
  app.add_option("--max-range", o->s.ladar.max_range, "Maximum ladar range, metres (0 = no limit)")->capture_default_str();
  app.add_option("--pose-error", o->pose_error, "Registration error DEG,M written into transforms.json [0,0]");
  app.add_option("--pose-error-scans", o->pose_error_scans,
                 "Scans that get the pose error: 'all' or 0-based indices I,J,... [every scan but 0, the anchor "
                 "`texel register` holds fixed by default, so a registered model stays in the truth's frame]");
  app.add_option("--poses", o->poses, "Pose generator: 'ring', 'cap' (random on a sphere cap) or a pose JSON file")
      ->capture_default_str();
  app.add_option("--radius", o->radius, "Camera distance R or range RMIN,RMAX from the look-at point (default: fit the scene)");
  app.add_option("--height", o->height, "Ring: camera height above the look-at point (default: fit the scene)")
      ->each([o](const std::string&) { o->has_height = true; });
  app.add_option("--look-at", o->look_at, "Look-at point X,Y,Z (default: the scene's centre)");
  return [o, scans_opt, unit_opt] {
    synth::SynthOptions& s = o->s;
    s.scene = o->scene;
    if (!o->color_size.empty()) parse_size("--color-size", o->color_size, s.color_w, s.color_h);
    if (!o->test_size.empty()) {
      parse_size("--test-size", o->test_size, s.test_w, s.test_h);
      // 0x0 means "the colour size" inside SynthOptions; given on the command line it is a mistake.
      if (s.test_w < 1 || s.test_h < 1)
        throw Error(fmt::format("--test-size must be between 1x1 and 16384x16384, got {}x{}", s.test_w, s.test_h));
    }
    if (!o->test_size.empty() && s.test_views == 0) spdlog::warn("--test-size applies to test views; --test-views is 0");
    if (!o->depth_size.empty()) parse_size("--depth-size", o->depth_size, s.depth_w, s.depth_h);
    if (o->depth_type == "z") s.depth_type = DepthType::Z;
    else if (o->depth_type == "range") s.depth_type = DepthType::Range;
    else throw Error(fmt::format("--depth-type must be 'z' or 'range', got '{}'", o->depth_type));
    if (o->depth_format == "exr") s.depth_format = synth::DepthFormat::Exr;
    else if (o->depth_format == "png16") s.depth_format = synth::DepthFormat::Png16;
    else throw Error(fmt::format("--depth-format must be 'exr' or 'png16', got '{}'", o->depth_format));
    if (!o->noise.empty()) {
      const auto v = parse_numbers("--noise", o->noise, 2, 2, "SIGMA0,SIGMA1");
      s.ladar.sigma0 = v[0];
      s.ladar.sigma1 = v[1];
    }
    if (!o->pose_error.empty()) {
      const auto v = parse_numbers("--pose-error", o->pose_error, 2, 2, "DEG,M");
      s.pose_error_deg = v[0];
      s.pose_error_m = v[1];
    }
    if (!o->distortion.empty()) {
      const auto v = parse_numbers("--distortion", o->distortion, 2, 6, "K1,K2[,P1,P2[,K3[,K4]]]");
      if (v.size() == 3) throw Error(fmt::format("--distortion expects K1,K2[,P1,P2[,K3[,K4]]], got '{}'", o->distortion));
      const auto at = [&](size_t i) { return i < v.size() ? v[i] : 0.0; };
      s.distortion = Distortion{at(0), at(1), at(4), at(5), at(2), at(3)};
    }
    if (o->pose_error_scans == "all") s.pose_error_all = true;
    else if (!o->pose_error_scans.empty())
      for (double v : parse_numbers("--pose-error-scans", o->pose_error_scans, 1, 1u << 20, "'all' or indices I,J,...")) {
        if (v != std::floor(v) || v < 0 || v > 1e6)
          throw Error(fmt::format("--pose-error-scans expects 'all' or 0-based indices, got '{}'", o->pose_error_scans));
        s.pose_error_scans.push_back(static_cast<int>(v));
      }
    if (o->poses == "ring") s.poses.kind = synth::PoseKind::Ring;
    else if (o->poses == "cap") s.poses.kind = synth::PoseKind::Cap;
    else {
      s.poses.kind = synth::PoseKind::File;
      s.poses.file = o->poses;
    }
    // Options a pose file or the cap generator would ignore are refused, not dropped in silence.
    if (s.poses.kind == synth::PoseKind::File) {
      std::string given;
      for (const auto& [flag, set] : {std::pair<const char*, bool>{"--scans", scans_opt->count() > 0}, {"--radius", !o->radius.empty()},
                                      {"--height", o->has_height}, {"--look-at", !o->look_at.empty()}})
        if (set) given += (given.empty() ? "" : ", ") + std::string(flag);
      if (!given.empty())
        throw Error(fmt::format("{} cannot be combined with the pose file '{}': its frames are the scans", given, o->poses));
    }
    if (o->has_height && s.poses.kind != synth::PoseKind::Ring)
      throw Error("--height applies to --poses ring only (a cap's heights come from its polar angles)");
    if (unit_opt->count() > 0 && s.depth_format != synth::DepthFormat::Png16)
      throw Error("--depth-unit applies to --depth-format png16 only (exr depth is in float metres)");
    if (!o->radius.empty()) {
      const auto v = parse_numbers("--radius", o->radius, 1, 2, "R or RMIN,RMAX");
      s.poses.radius_min = v[0];
      s.poses.radius_max = v.back();
    }
    if (o->has_height) s.poses.height = o->height;
    if (!o->look_at.empty()) {
      const auto v = parse_numbers("--look-at", o->look_at, 3, 3, "X,Y,Z");
      s.poses.look_at = Vec3d(v[0], v[1], v[2]);
    }
    s.Check();
    check_output_folder(o->out, {.marker = "transforms.json", .input = o->scene});
    // A pose file is an input too: inside --out it would be deleted with the folder.
    if (!s.poses.file.empty()) check_output_folder(o->out, {.input = s.poses.file});
    gpu::tune_allocator_for_rendering();
    synth::synthesize(s, o->out);
    std::fprintf(stderr, "wrote %s\n", o->out.c_str());
    return 0;
  };
}

}  // namespace texel::app
