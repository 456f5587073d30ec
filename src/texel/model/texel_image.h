#pragma once
// The texel data model: a scan (TexelImage) and a registered set of scans (TexelModel).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "texel/core/camera.h"
#include "texel/core/image.h"

namespace texel {

// The farthest a sensor or point may lie from the world origin, in metres, on any axis: the GPU
// works in float world coordinates (ECEF and UTM coordinates, up to ~1e7 m, fit).
inline constexpr double kMaxWorldCoordinate = 1e8;
// The end of every message about a coordinate beyond it (one wording for every loader).
inline std::string beyond_world() {
  return fmt::format("beyond the {:.0g} m that texel accepts (the GPU's float coordinates)", kMaxWorldCoordinate);
}

// One-sigma range noise: sigma0 + sigma1 r^2, plus the sampling term r theta / sqrt(12).
struct RangeNoise {
  double sigma0 = 0.002, sigma1 = 0.0015;
  double sensor(double r) const { return sigma0 + sigma1 * r * r; }
  double total(double r, double theta) const;  // DESIGN.md §4 sigma_i(r)
};

// A texel image: a range image fused with a colour image, with its calibration and pose.
struct TexelImage {
  std::string name;  // frame id, kept in written file names
  DepthGrid grid;
  // Range in metres along each sample's ray from the depth sensor's origin (one internal form:
  // z-depth is converted on load); 0 = no return. Row-major, grid.w x grid.h.
  std::vector<float> range;
  // DepthModel::Xyz only: each sample's unit ray in sensor axes (zero where no return).
  std::vector<Vec3f> xyz_rays;
  ImageU8 color;  // RGB8, sRGB encoded
  Intrinsics color_intrinsics;
  Mat4d world_from_color = Mat4d::Identity();  // transform_matrix (OpenGL camera axes)
  Mat4d color_from_depth = Mat4d::Identity();  // depth_to_color
  RangeNoise noise;
  DepthType source_depth_type = DepthType::Z;  // how the source stored depth
  double theta = 0;  // angular pitch of the range grid (DESIGN.md §3), set by finalize()

  std::filesystem::path color_path, depth_path;  // where it came from (for info)
  std::filesystem::path mask_path;               // native datasets: its mask_path, if any
  // `color` is a stand-in (a range-only capture's grey), not an image of the scene: nothing to
  // compare renders with. Empty color_path says the same for imported scans; a native dataset
  // keeps it as texel_color_placeholder (texel convert).
  bool color_placeholder = false;
  std::string no_returns_reason;  // why a loader left it without returns, when it knows (the depth scale)
  nlohmann::json extra = nlohmann::json::object();  // per-frame keys texel does not use

  Mat4d world_from_sensor() const { return world_from_color * color_from_depth; }
  Vec3d sensor_origin() const { return world_from_sensor().block<3, 1>(0, 3); }
  size_t index(int u, int v) const { return static_cast<size_t>(v) * grid.w + u; }
  bool valid(int u, int v) const { return is_return(range[index(u, v)]); }
  Vec3d unit_ray(int u, int v) const;
  // Back-projection of sample (u, v) into sensor axes / world (the one place, via camera.h).
  Vec3d point_sensor(int u, int v) const { return unit_ray(u, v) * static_cast<double>(range[index(u, v)]); }
  Vec3d point_world(int u, int v) const;
  // Continuous pixel position in the colour image of a point in sensor axes (texture coordinate
  // times the colour image size), through depth_to_color, the intrinsics and distortion.
  std::optional<Vec2d> color_pixel(const Vec3d& p_sensor) const;
  // Sets theta (and checks sizes); call after filling the fields.
  void finalize();
  size_t valid_count() const;
  // Whether the range grid has a cell to tessellate (at least 2x2). A thinner scan loads (its
  // points count) but contributes no triangles to renders and exports.
  bool tessellable() const { return grid.w >= 2 && grid.h >= 2; }
};

// A ground-truth (or any) camera view: intrinsics and camera-to-world pose.
struct CameraView {
  std::string name;
  Intrinsics intrinsics;
  Mat4d world_from_camera = Mat4d::Identity();
  std::filesystem::path color_path, depth_path;  // optional ground truth
  std::filesystem::path mask_path;               // optional: pixels eval compares (non-zero)
  double depth_scale = 1.0;                      // metres per unit of depth_path
  DepthType depth_type = DepthType::Z;
  nlohmann::json extra = nlohmann::json::object();
};

// Registered scans in one world frame, plus optional test views.
struct TexelModel {
  std::vector<TexelImage> scans;
  std::vector<CameraView> test_views;
  std::filesystem::path root;          // the dataset folder
  std::string source_format = "native";
  nlohmann::json metadata = nlohmann::json::object();  // top-level keys texel does not use
  Aabb bounds;                         // of all valid points, set by finalize()
  double r_1 = 0;                      // 1st percentile of all valid ranges (range confidence)

  void finalize();
  // A scan's colour camera as a view (for --view scan:K and leave-one-out).
  CameraView scan_view(size_t k) const;
};

}  // namespace texel
