#include "texel/synth/synthesize.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <tuple>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "texel/core/plural.h"
#include "texel/core/error.h"
#include "texel/core/lens.h"
#include "texel/core/log.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"
#include "texel/io/json_write.h"
#include "texel/synth/rng.h"
#include "texel/synth/scene_renderer.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace texel::synth {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Stream purposes for derive_seed: each kind of randomness has its own stream.
constexpr uint64_t kLadarStream = 1, kPoseErrorStream = 2;

[[noreturn]] void bad_option(const std::string& msg) { throw Error(msg); }  // the CLI names the command

// The depths a dataset's 16-bit PNG depth images must hold: the nearest and the farthest return
// over every scan, and which scan has each (for the message).
struct DepthExtent {
  double near = std::numeric_limits<double>::infinity(), far = 0;
  std::string near_scan, far_scan;
  void add(const std::string& name, const ImageF& d) {
    for (const float v : d.data)
      if (v > 0) {
        if (v < near) near = v, near_scan = name;
        if (v > far) far = v, far_scan = name;
      }
  }
};

// `x` rounded at `digits` significant digits, up or down, such that the number as printed
// ({:.<digits>g}) and read back passes `ok`: a printed bound that the option then refuses would be
// no suggestion at all.
template <class Ok>
std::string rounded_bound(double x, bool up, int digits, const Ok& ok) {
  const double step = std::pow(10.0, std::floor(std::log10(x)) - digits + 1);
  double v = (up ? std::ceil(x / step) : std::floor(x / step)) * step;
  std::string s = fmt::format("{:.{}g}", v, digits);
  for (int i = 0; i < 4 && !ok(std::strtod(s.c_str(), nullptr)); ++i)  // x / step just off an integer
    s = fmt::format("{:.{}g}", v += up ? step : -step, digits);
  return s;
}

// 16-bit PNG depth: refuses a --depth-unit that cannot hold the dataset's values faithfully
// (SynthOptions::depth_unit), checked once over every scan: the farthest depth beyond 65534 units,
// or a rounding error (uniform, sigma unit / sqrt(12)) above both the range noise at the nearest
// return and 0.1 % of its distance. The bounds it suggests pass as printed.
void check_png16_unit(const SynthOptions& o, const DepthExtent& e) {
  if (e.far == 0) return;  // no return at all: nothing to represent
  const double u = o.depth_unit, sqrt12 = std::sqrt(12.0);
  const double allowed = std::max(o.ladar.sigma0 + o.ladar.sigma1 * e.near * e.near, 0.001 * e.near);
  const auto holds_far = [&](double v) { return std::round(e.far / v) <= 65534; };
  const auto fine_enough = [&](double v) { return v / sqrt12 <= allowed; };
  const bool far_bad = !holds_far(u);
  if (!far_bad && fine_enough(u)) return;
  // The lower bound rounded up, the upper one down; more digits only where 3 leave no unit between.
  const double lo_x = e.far / 65534, hi_x = allowed * sqrt12;
  std::string lo, hi;
  const auto value = [](const std::string& t) { return std::strtod(t.c_str(), nullptr); };
  for (int digits = 3;; ++digits) {
    lo = rounded_bound(lo_x, true, digits, holds_far);
    hi = rounded_bound(hi_x, false, digits, fine_enough);
    if (value(lo) <= value(hi) || lo_x > hi_x || digits == 9) break;
  }
  if (value(lo) > value(hi))
    bad_option(fmt::format("--depth-unit {} m: no 16-bit PNG unit holds these scans: the farthest depth ({:.4g} m, in {}) "
                           "needs --depth-unit >= {}, the nearest return ({:.4g} m, in {}) <= {} (rounding within the "
                           "range noise); use --max-range, --depth-format exr or more --noise",
                           u, e.far, e.far_scan, lo, e.near, e.near_scan, hi));
  if (far_bad)
    bad_option(fmt::format("--depth-unit {} m: {} has depth up to {:.4g} m, beyond the 16-bit PNG's 65534 units ({:.4g} m); "
                           "use --depth-unit >= {} (at most {} for the nearest return, {:.4g} m in {}) or --max-range",
                           u, e.far_scan, e.far, 65534 * u, lo, hi, e.near, e.near_scan));
  bad_option(fmt::format("--depth-unit {} m is too coarse for {}: its rounding error ({:.3g} m) exceeds the range noise "
                         "and 0.1% of the nearest depth ({:.4g} m); use --depth-unit <= {} (at least {} for the farthest "
                         "depth, {:.4g} m in {})",
                         u, e.near_scan, u / sqrt12, e.near, hi, lo, e.far, e.far_scan));
}

// Writes a scan's range image as the configured depth type and file format; returns the file
// name relative to the dataset.
// A 16-bit PNG's depth is added to `extent`, checked once every scan is written (check_png16_unit).
std::string write_depth(const fs::path& root, const std::string& name, const ImageF& range, const Intrinsics& k,
                        const SynthOptions& o, DepthExtent& extent) {
  ImageF d(range.w, range.h, 1, 0.0f);
  for (int v = 0; v < range.h; ++v)
    for (int u = 0; u < range.w; ++u) {
      const float r = range.at(u, v);
      if (r > 0) d.at(u, v) = o.depth_type == DepthType::Z ? static_cast<float>(range_to_z(k, u, v, r)) : r;
    }
  if (o.depth_format == DepthFormat::Exr) {
    const std::string rel = "depth/" + name + ".exr";
    save_exr(root / rel, d);
    return rel;
  }
  extent.add(name, d);
  ImageU16 png(d.w, d.h, 1, 0);
  for (size_t i = 0; i < d.data.size(); ++i) {
    if (!(d.data[i] > 0)) continue;
    // Clamped below 65535 ("no return"): a unit too fine for the farthest depth is refused later.
    const double units = std::round(d.data[i] / o.depth_unit);
    png.data[i] = static_cast<uint16_t>(std::clamp(units, 1.0, 65534.0));
  }
  const std::string rel = "depth/" + name + ".png";
  save_png16(root / rel, png);
  return rel;
}

}  // namespace

void SynthOptions::Check() const {
  auto finite_nonneg = [](double v) { return std::isfinite(v) && v >= 0; };
  if (scans < 1 || scans > 10000) bad_option(fmt::format("--scans must be in 1..10000, got {}", scans));
  if (test_views < 0 || test_views > 10000) bad_option(fmt::format("--test-views must be in 0..10000, got {}", test_views));
  if (test_w < 0 || test_h < 0 || test_w > 16384 || test_h > 16384 || (test_w == 0) != (test_h == 0))
    bad_option(fmt::format("--test-size must be between 1x1 and 16384x16384, got {}x{}", test_w, test_h));
  if (color_w < 1 || color_h < 1 || color_w > 16384 || color_h > 16384)
    bad_option(fmt::format("--color-size must be between 1x1 and 16384x16384, got {}x{}", color_w, color_h));
  if (depth_w < 2 || depth_h < 2 || depth_w > 16384 || depth_h > 16384)
    bad_option(fmt::format("--depth-size must be between 2x2 (a range grid needs a cell to tessellate) and 16384x16384, got {}x{}",
                           depth_w, depth_h));
  if (!(fov_x_deg > 1 && fov_x_deg < 170)) bad_option(fmt::format("--fov must be in (1, 170) degrees, got {}", fov_x_deg));
  if (supersample < 1 || supersample > 8) bad_option(fmt::format("--supersample must be in 1..8, got {}", supersample));
  if (!(depth_unit > 0) || !std::isfinite(depth_unit)) bad_option(fmt::format("--depth-unit must be > 0, got {}", depth_unit));
  if (!finite_nonneg(ladar.sigma0) || !finite_nonneg(ladar.sigma1))
    bad_option(fmt::format("--noise must be two finite numbers >= 0, got {},{}", ladar.sigma0, ladar.sigma1));
  if (!finite_nonneg(ladar.beam_sigma) || ladar.beam_sigma > 10)
    bad_option(fmt::format("--beam must be in 0..10 ladar pixels, got {}", ladar.beam_sigma));
  if (!(ladar.dropout >= 0 && ladar.dropout <= 1)) bad_option(fmt::format("--dropout must be in 0..1, got {}", ladar.dropout));
  if (!finite_nonneg(ladar.max_range)) bad_option(fmt::format("--max-range must be >= 0 (0 = no limit), got {}", ladar.max_range));
  if (!finite_nonneg(pose_error_deg) || !finite_nonneg(pose_error_m) || pose_error_deg > 180)
    bad_option(fmt::format("--pose-error must be DEG,M with 0 <= DEG <= 180 and M >= 0, got {},{}", pose_error_deg, pose_error_m));
  for (int k : pose_error_scans)
    if (k < 0) bad_option(fmt::format("--pose-error-scans takes 0-based scan indices, got {}", k));
  for (const auto& r : {poses.radius_min, poses.radius_max})
    if (r && !(*r > 0 && std::isfinite(*r))) bad_option(fmt::format("--radius must be > 0, got {}", *r));
  if (poses.radius_min && poses.radius_max && *poses.radius_min > *poses.radius_max)
    bad_option(fmt::format("--radius RMIN,RMAX needs RMIN <= RMAX, got {},{}", *poses.radius_min, *poses.radius_max));
  if (poses.height && !std::isfinite(*poses.height)) bad_option("--height must be finite");
  if (poses.look_at && !poses.look_at->allFinite()) bad_option("--look-at must be finite");
  if (poses.kind == PoseKind::File && poses.file.empty()) bad_option("a pose file is needed for file poses");
  const Distortion& d = distortion;
  for (double c : {d.k1, d.k2, d.k3, d.k4, d.p1, d.p2})
    if (!(std::abs(c) <= 10))
      bad_option(fmt::format("--distortion coefficients must be finite and within +-10, got {},{},{},{},{},{}", d.k1, d.k2,
                             d.p1, d.p2, d.k3, d.k4));
  if (d.any()) {
    // Every pixel of the scans' and the truth's images needs a ray: the lens must not fold inside them.
    for (const Intrinsics& k : {color_intrinsics(), test_intrinsics()})
      if (const auto px = k.border_pixel_without_ray())
        bad_option(fmt::format("--distortion {},{},{},{},{},{} folds inside the {}x{} image at --fov {} (no ray "
                               "through pixel {:.0f},{:.0f}): weaken it or narrow the field of view",
                               d.k1, d.k2, d.p1, d.p2, d.k3, d.k4, k.w, k.h, fov_x_deg, px->x(), px->y()));
  }
}

Intrinsics SynthOptions::color_intrinsics() const {
  Intrinsics k;
  k.w = color_w;
  k.h = color_h;
  k.fx = k.fy = color_w / (2 * std::tan(0.5 * fov_x_deg * kPi / 180));
  k.cx = color_w / 2.0;
  k.cy = color_h / 2.0;
  k.distortion = distortion;
  return k;
}

Intrinsics SynthOptions::depth_intrinsics() const {
  const Intrinsics c = color_intrinsics();
  // Through a lens the co-axial ladar spans the camera's whole field: the pinhole that covers
  // every colour pixel's ray (wider than the camera's pinhole for barrel distortion).
  return (c.distortion.any() ? plan_lens_warp(c).pinhole : c).scaled_to(depth_w, depth_h);
}

Intrinsics SynthOptions::test_intrinsics() const {
  const Intrinsics k = color_intrinsics();
  if (!(test_w > 0 && test_h > 0)) return k;
  if (int64_t{test_w} * k.h == int64_t{test_h} * k.w) return k.scaled_to(test_w, test_h);
  // Another aspect ratio: the colour camera's vertical field of view and pixel shape (a 4:3 camera's
  // scale on both axes would stretch a 16:9 view's pixels), the principal point where it sits.
  Intrinsics t = k;
  const double s = double(test_h) / k.h;
  t.fx = k.fx * s;
  t.fy = k.fy * s;
  t.cx = k.cx * double(test_w) / k.w;
  t.cy = k.cy * s;
  t.w = test_w;
  t.h = test_h;
  return t;
}

void synthesize(const SynthOptions& opts, const fs::path& out, gpu::Context* ctx) {
  opts.Check();
  if (opts.scene.empty()) return synthesize(make_builtin_scene(), opts, out, ctx);
  Scene scene = load_scene(opts.scene);
  // Fit the orbit to the field of view actually used (the smaller of the two).
  const Intrinsics k = opts.color_intrinsics();
  const double fov = 2 * std::atan(0.5 * std::min(k.w / k.fx, k.h / k.fy));
  scene.hint = object_view_hint(scene.bounds(), fov);
  synthesize(scene, opts, out, ctx);
}

namespace {

// A camera's images through its lens (core/lens.h): drawn on the pinhole canvas, resampled. The
// warp depends on the intrinsics only, so the scans share one and the test views another.
// Colour: 2 x 2 sub-samples per pixel, each bilinear on a canvas at twice the density, so the
// supersampled canvas's box filter carries over (one bilinear sample would blur the image by about
// half a pixel, which the eval truth must not have); the canvas takes half the supersampling.
class LensCamera {
 public:
  static constexpr int kOversample = 2;
  LensCamera(const SceneRenderer& r, const Intrinsics& k) : renderer_(r), k_(k) {
    if (!k.distortion.any()) return;
    color_warp_ = plan_lens_warp(k, kOversample);
    depth_warp_ = plan_lens_warp(k);
  }
  ImageF color(const Mat4d& pose, int supersample) const {
    if (!color_warp_) return renderer_.color(k_, pose, supersample);
    const int canvas_ss = std::max(1, (supersample + kOversample - 1) / kOversample);
    return warp_image(*color_warp_, renderer_.color(color_warp_->pinhole, pose, canvas_ss));
  }
  // The side of the largest colour or depth canvas this camera draws: checked against the GL
  // limit before anything is rendered, so a size that cannot be drawn fails at once.
  int largest_canvas(int supersample) const {
    const Intrinsics& c = color_warp_ ? color_warp_->pinhole : k_;
    const int s = color_warp_ ? std::max(1, (supersample + kOversample - 1) / kOversample) : supersample;
    const Intrinsics& d = depth_warp_ ? depth_warp_->pinhole : k_;
    return std::max({c.w * s, c.h * s, d.w, d.h});
  }
  bool has_lens() const { return color_warp_.has_value(); }
  // Range and z at each pixel centre; through a lens at the pixel's own ray, from the canvas pixels
  // around it on one surface or the nearest at a depth edge (warp_range_z: no mixing across edges).
  ImageF range(const Mat4d& pose) const {
    if (!depth_warp_) return renderer_.range(k_, pose);
    return warp_range_z(*depth_warp_, renderer_.range(depth_warp_->pinhole, pose));
  }

 private:
  const SceneRenderer& renderer_;
  Intrinsics k_;
  std::optional<LensWarp> color_warp_, depth_warp_;
};

}  // namespace

void synthesize(const Scene& scene, const SynthOptions& opts, const fs::path& out, gpu::Context* ctx) {
  opts.Check();
  StageTimer timer("synth");
  std::unique_ptr<gpu::Context> own;
  if (ctx) ctx->make_current();
  else own = gpu::create_headless_context();

  const SceneRenderer renderer(scene);
  const PoseSet poses = make_poses(opts.poses, scene.hint, opts.scans, opts.test_views, opts.seed);
  // Sensors beyond the world extent every command accepts are the options' fault: say which.
  for (const auto* set : {&poses.scans, &poses.tests})
    for (size_t i = 0; i < set->size(); ++i)
      if (const double far = (*set)[i].block<3, 1>(0, 3).cwiseAbs().maxCoeff(); !(far <= kMaxWorldCoordinate))
        bad_option(fmt::format("{} {} would sit {:.3g} m from the origin, beyond the {:g} m texel accepts: {}",
                               set == &poses.scans ? "scan" : "test view", i, far, kMaxWorldCoordinate,
                               opts.poses.kind == PoseKind::File ? "check the pose file " + opts.poses.file.string()
                                                                 : std::string("lower --radius, --height or --look-at")));
  const Intrinsics kc = opts.color_intrinsics(), kd = opts.depth_intrinsics();
  const int m = beam_oversample(opts.ladar.beam_sigma, kd.w, kd.h, opts.ladar.max_oversample, renderer.max_size());
  spdlog::info("synth: scene {} ({} triangles), {} scans {}x{} colour / {}x{} depth (beam oversampling {}), {} test views",
               scene.name, scene.triangle_count(), poses.scans.size(), kc.w, kc.h, kd.w, kd.h, m, poses.tests.size());

  // Which scans get the pose error: checked here, where the pose set gives the scan count.
  // An index past the last scan is refused even without a pose error (it names no scan either way).
  std::vector<bool> perturb(poses.scans.size(), false);
  for (int k : opts.pose_error_all ? std::vector<int>{} : opts.pose_error_scans)
    if (k >= static_cast<int>(perturb.size()))
      bad_option(fmt::format("--pose-error-scans {}: there {} (0-based)", k, (perturb.size() == 1 ? "is " : "are ") + counted(perturb.size(), "scan")));
  if (opts.pose_error_deg > 0 || opts.pose_error_m > 0) {
    if (opts.pose_error_all) std::fill(perturb.begin(), perturb.end(), true);
    else if (opts.pose_error_scans.empty()) std::fill(perturb.begin() + (perturb.empty() ? 0 : 1), perturb.end(), true);
    for (int k : opts.pose_error_all ? std::vector<int>{} : opts.pose_error_scans) perturb[k] = true;
  } else if (opts.pose_error_all || !opts.pose_error_scans.empty()) {
    spdlog::warn("synth: --pose-error-scans has no effect without --pose-error");
  }
  json perturbed_scans = json::array();
  for (size_t i = 0; i < perturb.size(); ++i)
    if (perturb[i]) perturbed_scans.push_back(i);

  AtomicDir dir(out);
  const fs::path root = dir.path();
  for (const char* sub : {"images", "depth", "images_test", "depth_test"}) fs::create_directories(root / sub);

  json top;
  top["camera_model"] = "PINHOLE";
  put_intrinsics(top, kc);
  json dk;
  put_intrinsics(dk, kd);
  top["depth_intrinsics"] = dk;
  top["depth_type"] = to_string(opts.depth_type);
  top["depth_unit_scale_factor"] = opts.depth_format == DepthFormat::Exr ? 1.0 : opts.depth_unit;
  top["range_noise"] = {{"sigma0", opts.ladar.sigma0}, {"sigma1", opts.ladar.sigma1}};
  top["texel_version"] = TEXEL_VERSION;
  top["texel_synth"] = {{"scene", scene.name},
                        {"seed", opts.seed},
                        {"supersample", opts.supersample},
                        {"beam_sigma", opts.ladar.beam_sigma},
                        {"beam_oversample", m},
                        {"dropout", opts.ladar.dropout},
                        {"max_range", opts.ladar.max_range},
                        {"pose_error_deg", opts.pose_error_deg},
                        {"pose_error_m", opts.pose_error_m},
                        {"pose_error_scans", perturbed_scans}};
  if (opts.distortion.any()) {  // the lens is in the intrinsics (OPENCV); here as the option was given
    const Distortion& d = opts.distortion;
    top["texel_synth"]["distortion"] = {d.k1, d.k2, d.p1, d.p2, d.k3, d.k4};
  }
  top["frames"] = json::array();
  json truth = {{"frames", json::array()}};

  const LensCamera scan_camera(renderer, kc);
  const Intrinsics kt = opts.test_intrinsics();
  const LensCamera test_camera(renderer, kt);
  for (const auto& [flag, cam, k] : {std::tuple<const char*, const LensCamera&, const Intrinsics&>{"--color-size", scan_camera, kc},
                                     {"--test-size", test_camera, kt}})
    if (const int side = cam.largest_canvas(opts.supersample); side > renderer.max_size())
      bad_option(fmt::format("{} {}x{} at --supersample {} needs a render {} pixels on a side{}, beyond this GL's limit of {}: "
                             "lower the size or --supersample",
                             flag, k.w, k.h, opts.supersample, side, cam.has_lens() ? " (the lens's canvas)" : "",
                             renderer.max_size()));
  Progress progress("synth", poses.scans.size() + poses.tests.size());
  DepthExtent extent;  // 16-bit PNG depth: over every scan
  for (size_t i = 0; i < poses.scans.size(); ++i) {
    const std::string name = fmt::format("scan_{:03d}", i);
    const Mat4d& pose = poses.scans[i];
    const std::string image = "images/" + name + ".png";
    save_png(root / image, encode_scan_color(scan_camera.color(pose, opts.supersample)));
    // Co-axial ladar: the depth sensor's pose is the colour camera's.
    const ImageF range = simulate_ladar(renderer, kd, pose, opts.ladar, derive_seed(opts.seed, kLadarStream, i));
    const std::string depth = write_depth(root, name, range, kd, opts, extent);
    const Mat4d written =
        perturb[i] ? perturb_pose(pose, opts.pose_error_deg, opts.pose_error_m, derive_seed(opts.seed, kPoseErrorStream, i)) : pose;
    top["frames"].push_back({{"file_path", image}, {"depth_file_path", depth}, {"transform_matrix", matrix_to_json(written)}});
    truth["frames"].push_back(
        {{"file_path", image}, {"transform_matrix_true", matrix_to_json(pose)}, {"transform_matrix_written", matrix_to_json(written)}});
    progress.step();
  }
  if (opts.depth_format == DepthFormat::Png16) check_png16_unit(opts, extent);  // before the test views

  json tests;
  tests["camera_model"] = "PINHOLE";
  put_intrinsics(tests, kt);
  tests["depth_type"] = "z";
  tests["depth_unit_scale_factor"] = 1.0;
  tests["frames"] = json::array();
  for (size_t j = 0; j < poses.tests.size(); ++j) {
    const std::string name = fmt::format("test_{:03d}", j);
    const Mat4d& pose = poses.tests[j];
    const std::string image = "images_test/" + name + ".png", depth = "depth_test/" + name + ".exr";
    save_png(root / image, encode_truth_color(test_camera.color(pose, opts.supersample)));
    // Ground-truth z at each pixel centre (one exact sample, no beam, no noise).
    const ImageF rz = test_camera.range(pose);
    ImageF z(rz.w, rz.h, 1, 0.0f);
    for (size_t p = 0; p < z.data.size(); ++p) z.data[p] = rz.data[2 * p + 1];
    save_exr(root / depth, z);
    tests["frames"].push_back({{"file_path", image}, {"depth_file_path", depth}, {"transform_matrix", matrix_to_json(pose)}});
    progress.step();
  }

  write_file_atomic(root / "transforms.json", dataset_json_text(top, root / "transforms.json"));
  write_file_atomic(root / "transforms_test.json", dataset_json_text(tests, root / "transforms_test.json"));
  write_file_atomic(root / "true_poses.json", dataset_json_text(truth, root / "true_poses.json"));
  // Read back as any command would, before it replaces --out: options that leave no valid depth
  // (a range limit below the scene, noise that throws every return away) or poses beyond float
  // range are refused here rather than by the next command.
  try {
    (void)load_dataset(root);
  } catch (const Error& e) {
    // The message names `out`, not the staging folder (texel::Error shows it so).
    const std::string why = e.what();
    fail(out, "these options give a dataset that texel cannot use, so nothing was written: " + why);
  }
  dir.commit();
  spdlog::info("synth: wrote {}", out.string());
}

}  // namespace texel::synth
